//! SO(3) and S² sampling.

mod sphere;

pub use sphere::fibonacci_sphere;
