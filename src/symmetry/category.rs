//! The paper's five symmetry categories (plus asymmetric).

use serde::{Deserialize, Serialize};

/// ES6D's symmetry category, decided from |A_O| and |AC_O| (paper §3.3, supplement).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Category {
    /// No proper symmetry (|A_O| = 0).
    Asymmetric = 0,
    /// One continuous axis only (|A_O| = |AC_O| = 2): cone, bowl.
    Continuous = 1,
    /// One discrete axis of finite order (|A_O| = 2, |AC_O| = 0): pyramid.
    Discrete = 2,
    /// Continuous about every axis: sphere.
    Spherical = 3,
    /// One continuous axis plus 2-fold flips perpendicular to it (|AC_O| = 2 < |A_O|): cylinder.
    ContinuousWithFlips = 4,
    /// Several discrete axes (|A_O| > 2, |AC_O| = 0): cube, box.
    MultiDiscrete = 5,
}

impl Category {
    /// The paper's category number (0 for asymmetric).
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The category from its number.
    pub fn from_number(n: u8) -> Option<Category> {
        Some(match n {
            0 => Category::Asymmetric,
            1 => Category::Continuous,
            2 => Category::Discrete,
            3 => Category::Spherical,
            4 => Category::ContinuousWithFlips,
            5 => Category::MultiDiscrete,
            _ => return None,
        })
    }

    /// A short human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            Category::Asymmetric => "asymmetric",
            Category::Continuous => "continuous axis",
            Category::Discrete => "single discrete axis",
            Category::Spherical => "spherical",
            Category::ContinuousWithFlips => "continuous axis with perpendicular flips",
            Category::MultiDiscrete => "multiple discrete axes",
        }
    }

    /// The category from the paper's counts: `n_axis_angles` = |A_O| (each axis line counts twice,
    /// ±e) and `n_continuous` = |AC_O|; `all_continuous_sphere` marks the spherical case.
    pub fn from_counts(n_axis_angles: usize, n_continuous: usize) -> Category {
        match (n_axis_angles, n_continuous) {
            (0, _) => Category::Asymmetric,
            (2, 2) => Category::Continuous,
            (2, _) => Category::Discrete,
            (a, c) if c == a => Category::Spherical,
            (_, c) if c >= 2 && c < n_axis_angles && c <= 2 => Category::ContinuousWithFlips,
            (_, 0) => Category::MultiDiscrete,
            // More than one continuous axis line but not all: geometrically this forces a sphere.
            _ => Category::Spherical,
        }
    }
}
