//! The musculoskeletal system: the skeleton driven by the muscles of both legs and the passive
//! joint moments. Shared by the forward simulator and the collocation transcription.
//!
//! Muscles are indexed globally as `leg · n + m` (leg 0 = right, 1 = left; `m` the muscle's
//! index in the model file).

use crate::model::{Model, PathValues};
use crate::muscle::contraction::{self, ContractionEval};
use crate::skeleton::passive::passive_moments;
use crate::skeleton::{Leg, Skeleton};

/// A model ready for simulation.
#[derive(Debug, Clone)]
pub struct System {
    pub model: Model,
    pub skeleton: Skeleton,
}

/// Joint moments of one leg and where they come from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointMoments {
    /// Net (muscle + passive) moments: hip flexion, knee flexion, ankle dorsiflexion [N m].
    pub net: [f64; 3],
    pub muscle: [f64; 3],
    pub passive: [f64; 3],
}

impl System {
    pub fn new(model: Model) -> Self {
        let skeleton = Skeleton::new(&model);
        System { model, skeleton }
    }

    /// Muscles per leg.
    #[inline]
    pub fn n_muscles(&self) -> usize {
        self.model.muscles.len()
    }

    /// Global muscle index.
    #[inline]
    pub fn muscle_id(&self, leg: Leg, m: usize) -> usize {
        leg as usize * self.n_muscles() + m
    }

    /// Name of a global muscle, e.g. `GMAX_r`.
    pub fn muscle_label(&self, id: usize) -> String {
        let n = self.n_muscles();
        let side = if id < n { "r" } else { "l" };
        format!("{}_{}", self.model.muscles[id % n].name, side)
    }

    /// Path length and moment arms of every muscle of a leg at joint angles β.
    pub fn paths(&self, beta: &[f64; 3]) -> Vec<PathValues> {
        self.model
            .muscles
            .iter()
            .map(|m| m.path.evaluate(beta))
            .collect()
    }

    /// [`System::paths`] into a reused buffer.
    pub fn paths_into(&self, beta: &[f64; 3], out: &mut Vec<PathValues>) {
        out.clear();
        out.extend(self.model.muscles.iter().map(|m| m.path.evaluate(beta)));
    }

    /// Contraction state of muscle `m` (per-leg index).
    #[inline]
    pub fn contraction(
        &self,
        m: usize,
        a: f64,
        l_norm: f64,
        v_norm: f64,
        mtu_length: f64,
    ) -> ContractionEval {
        contraction::evaluate(&self.model.muscles[m], a, l_norm, v_norm, mtu_length)
    }

    /// Net joint moments of a leg from its tendon forces (per-leg order) at joint angles β.
    pub fn joint_moments(
        &self,
        beta: &[f64; 3],
        paths: &[PathValues],
        tendon_forces: &[f64],
        include_passive: bool,
    ) -> JointMoments {
        let mut muscle = [0.0; 3];
        for (p, &f) in paths.iter().zip(tendon_forces) {
            for j in 0..3 {
                muscle[j] += p.moment_arm[j] * f;
            }
        }
        let passive = if include_passive {
            passive_moments(&self.model.passive, beta).0
        } else {
            [0.0; 3]
        };
        JointMoments {
            net: [0, 1, 2].map(|j| muscle[j] + passive[j]),
            muscle,
            passive,
        }
    }

    /// Whole-body metabolic power [W] from the muscles' total: Σ muscles + rest-of-body rate ×
    /// body mass (seed: 3.2 W/kg, from Umberger, Gerritsen & Martin 2006).
    pub fn whole_body_metabolic_power(&self, muscles_total: f64) -> f64 {
        muscles_total + self.model.rest_of_body_rate * self.model.body_mass
    }
}
