//! The order decision on a refined axis line: continuous (a surface of revolution that lands on
//! itself at generic angles), unless an order above ρ lands clearly better than its own half
//! step; else the largest finite order whose every power lands as well as the best one.
//!
//! Entry points: [`Ctx::decide_order`] and [`Ctx::generic_angles`].

use super::analysis::{Ctx, Detection, REFINE_CAP, REFINE_PROBES};
use super::closure::canonical;
use super::refine::{AxisLine, refine_line};
use super::search::large_turns;
use super::test::TestStats;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// The half step π/n of a continuous axis must land at least this much (units of d) worse than
/// the identity before the order n may beat it ([`Ctx::high_order_beating_half_step`]).
const MIN_GENERIC_EXCESS: f64 = 0.001;

impl Ctx<'_> {
    /// The order of a refined line: the continuous test, then the passing orders and closure
    /// (every power of the generator must pass).
    pub(super) fn decide_order(&self, line: AxisLine) -> Option<Detection> {
        let crit = &self.opts.criteria;
        if line.offset.norm() > crit.max_axis_offset {
            return None;
        }
        // Continuous first: a surface of revolution (slippage) that also lands on itself at
        // generic angles. Without normals (no probe point has neighbours enough for PCA) every
        // generic angle must pass the strict test.
        let generic = self.generic_angles();
        let slip = self
            .test
            .slip_share(&line.dir, &line.offset, crit.slip_angle_deg.to_radians());
        // The generic angles' statistics, when every one passes (the first one's mean is the
        // residual of a continuous detection).
        let generic_stats: Option<Vec<TestStats>> = match slip {
            Some(slip) if slip <= crit.max_slip_share => generic
                .iter()
                .map(|&a| self.continuous_stats(&Self::rot(&line, a), &line.offset))
                .collect(),
            Some(_) => None,
            None => generic
                .iter()
                .map(|&a| self.pass_stats(&Self::rot(&line, a), &line.offset))
                .collect(),
        };
        let Some(generic_stats) = generic_stats else {
            return self.decide_finite_order(line, slip.is_none());
        };
        let as_continuous = Detection {
            line,
            order: None,
            residual: generic_stats[0].mean,
            provisional: false,
        };
        let Some(n) = self.high_order_beating_half_step(&line) else {
            return Some(as_continuous);
        };
        // The line was refined on small or foreign angles (the generic ones pass): hold its
        // direction and position with C_n's large turns before the powers of 2π/n are
        // compared. A point cloud's centroid is itself a sample mean (≈ 0.2 % d off the axis
        // for 30 000 points), enough to fail the powers of a 23-tooth gear's hub side.
        let (refined, _) = refine_line(
            self.test,
            line,
            &large_turns(n),
            true,
            REFINE_PROBES,
            REFINE_CAP,
            0.003,
        );
        let refined = AxisLine {
            dir: canonical(refined.dir),
            offset: refined.offset,
        };
        // No order whose powers all land: the line stays what the continuous test found (a
        // noisy ribbed body, T-LESS obj 3 at 0.4 mm, was otherwise lost altogether).
        self.decide_finite_order(refined, slip.is_none())
            .or_else(|| self.decide_finite_order(line, slip.is_none()))
            .or(Some(Detection {
                provisional: true,
                ..as_continuous
            }))
    }

    /// The angles at which a continuous axis must land on itself: none of them near a rotation
    /// of small order.
    pub(super) fn generic_angles(&self) -> [f64; 4] {
        [
            137.507_764f64.to_radians(),
            1.0,
            TAU / (2 * self.opts.max_order + 1) as f64,
            0.3,
        ]
    }

    /// The finite order of a line that is not a surface of revolution: the largest order whose
    /// every power lands as well as the best one. `no_normals`: the slippage test could not be
    /// read, and a line that passes every order counts as continuous.
    fn decide_finite_order(&self, line: AxisLine, no_normals: bool) -> Option<Detection> {
        let max = self.opts.max_order;
        // Mean residuals by angle (bit pattern), so no rotation of this line is tested twice.
        let memo: std::cell::RefCell<std::collections::HashMap<u64, f64>> = Default::default();
        let residual_at = |a: f64| -> f64 {
            if a == 0.0 {
                // Rotating by 0 leaves every probe point exactly where it is.
                return self.test.identity_mean();
            }
            if let Some(&m) = memo.borrow().get(&a.to_bits()) {
                return m;
            }
            let m = self.stats(&Self::rot(&line, a), &line.offset).mean;
            memo.borrow_mut().insert(a.to_bits(), m);
            m
        };
        // The orders are independent tests: both cores take part.
        let tested: Vec<(u32, Option<f64>)> = (2..=max)
            .into_par_iter()
            .map(|n| {
                let s = self.pass_stats(&Self::rot(&line, TAU / n as f64), &line.offset);
                (n, s.map(|s| s.mean))
            })
            .collect();
        let mut passing: Vec<u32> = Vec::new();
        for &(n, mean) in &tested {
            if let Some(m) = mean {
                memo.borrow_mut().insert((TAU / n as f64).to_bits(), m);
                passing.push(n);
            }
        }
        // Every order up to the search limit passes without a slippage test:
        // continuous for all practical purposes.
        if no_normals && passing.len() as u32 == max - 1 {
            return Some(Detection {
                line,
                order: None,
                residual: residual_at(self.generic_angles()[0]),
                provisional: false,
            });
        }
        // On shapes whose surface barely moves under a wrong rotation (a fine pyramid), many
        // orders pass the tolerance; the true order is the one that lands at the noise level.
        // Keep the orders whose residual is close to the best, then take the largest of them
        // whose every power also lands that well.
        let residuals: Vec<(u32, f64)> = passing
            .iter()
            .map(|&n| (n, residual_at(TAU / n as f64)))
            .collect();
        let best = residuals.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        // "Close": within 5 % of the identity's own residual (the sampling level) plus a quarter
        // of the best order's excess over it (approximate symmetries of real objects).
        let identity = residual_at(0.0);
        let close = |r: f64| r <= best + 0.25 * (best - identity).max(0.0) + 0.05 * identity;
        let candidates: Vec<u32> = residuals
            .iter()
            .filter(|r| close(r.1))
            .map(|r| r.0)
            .collect();
        for &n in candidates.iter().rev() {
            let powers_ok = (2..=n / 2).all(|k| {
                let g = gcd(k, n);
                (g != 1 && candidates.contains(&(n / g)))
                    || close(residual_at(TAU * k as f64 / n as f64))
            });
            if powers_ok {
                return Some(Detection {
                    line,
                    order: Some(n),
                    residual: residual_at(TAU / n as f64),
                    provisional: false,
                });
            }
        }
        None
    }

    /// The largest order n above ρ that lands clearly better than its own half step π/n on a line
    /// that passed the continuous test: gear teeth, bolt circles and flutes, which cover too
    /// little of the surface for the slippage test, and n-gon pyramids or prisms whose corners
    /// the slippage test misses where it reads PCA normals (noisy meshes, point clouds). The
    /// residual at 2π/n must exceed the identity's by at most half of what π/n does, and that
    /// by at least [`MIN_GENERIC_EXCESS`]: a surface of revolution lands equally well at every
    /// angle, noise included. The half step is the angle farthest from every rotation of C_n,
    /// so no fixed "generic" angle can fall near a multiple of 2π/n (137.5° is 2.5° from 3·45°,
    /// and hid an 8-tooth gear). Above ρ an order counts as continuous, so this changes the
    /// reported order, never the category.
    fn high_order_beating_half_step(&self, line: &AxisLine) -> Option<u32> {
        if self.opts.rho >= self.opts.max_order {
            return None;
        }
        let identity = self.test.identity_mean();
        (self.opts.rho + 1..=self.opts.max_order)
            .into_par_iter()
            .filter(|&n| {
                let half_step = self
                    .stats(&Self::rot(line, PI / n as f64), &line.offset)
                    .mean
                    - identity;
                half_step >= MIN_GENERIC_EXCESS
                    && self
                        .pass_stats(&Self::rot(line, TAU / n as f64), &line.offset)
                        .is_some_and(|s| s.mean - identity <= 0.5 * half_step)
            })
            .max()
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}
