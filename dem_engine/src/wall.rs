//! Planar walls (fixed or moving with a constant, user-settable velocity).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// An infinite plane through `point` with unit `normal` pointing into the region where the
/// particles live. Particles interact with it from the normal side with the same contact
/// law as particle pairs, effective radius R* = R and mass m* = m.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Wall {
    /// a point of the plane (m); moves with `velocity`
    pub point: Vector3<f64>,
    /// unit normal pointing towards the particles (-)
    pub normal: Vector3<f64>,
    /// translational velocity (m/s), default 0
    pub velocity: Vector3<f64>,
    /// total force exerted by the particles ON the wall at the last force evaluation (N)
    pub force: Vector3<f64>,
}

impl Wall {
    /// Fixed wall; `normal` is normalised.
    pub fn new(point: Vector3<f64>, normal: Vector3<f64>) -> Self {
        Self {
            point,
            normal: normal.normalize(),
            velocity: Vector3::zeros(),
            force: Vector3::zeros(),
        }
    }
    /// Same wall moving with velocity `v` (m/s).
    pub fn moving(mut self, v: Vector3<f64>) -> Self {
        self.velocity = v;
        self
    }
    /// Signed distance (m) of point `x` from the plane, positive on the normal side.
    #[inline]
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        (x - self.point).dot(&self.normal)
    }
    /// The six walls of the box `[lo, hi]` (normals pointing inwards): x−, x+, y−, y+, z−, z+.
    pub fn box_walls(lo: Vector3<f64>, hi: Vector3<f64>) -> Vec<Wall> {
        let mut w = Vec::with_capacity(6);
        for k in 0..3 {
            let mut n = Vector3::zeros();
            n[k] = 1.0;
            w.push(Wall::new(lo, n));
            w.push(Wall::new(hi, -n));
        }
        w
    }
}
