//! Helpers shared by the point-cloud tests: scratch folders, an independent f64 rigid motion
//! (Rodrigues' formula, not the crate's algebra), ulps.
#![allow(dead_code)]

use dualquat::DDualQuat;
use glam::{DQuat, DVec3};
use std::path::{Path, PathBuf};

/// A fresh, empty folder for one test, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("dualquat-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// The names in the folder, sorted.
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A file of the test data folder.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A rigid motion written twice: as the crate's dual quaternion (what the code under test
/// gets) and as a rotation matrix from Rodrigues' formula plus a translation (the oracle).
pub struct Rigid {
    pub q: DDualQuat,
    pub m: [[f64; 3]; 3],
    pub t: [f64; 3],
}

impl Rigid {
    /// `deg` degrees about `axis` (normalised here), then `t`.
    pub fn new(axis: [f64; 3], deg: f64, t: [f64; 3]) -> Self {
        let l = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let k = [axis[0] / l, axis[1] / l, axis[2] / l];
        let (s, c) = deg.to_radians().sin_cos();
        let v = 1.0 - c;
        let m = [
            [
                c + k[0] * k[0] * v,
                k[0] * k[1] * v - k[2] * s,
                k[0] * k[2] * v + k[1] * s,
            ],
            [
                k[1] * k[0] * v + k[2] * s,
                c + k[1] * k[1] * v,
                k[1] * k[2] * v - k[0] * s,
            ],
            [
                k[2] * k[0] * v - k[1] * s,
                k[2] * k[1] * v + k[0] * s,
                c + k[2] * k[2] * v,
            ],
        ];
        let q = DDualQuat::from_rotation_translation(
            DQuat::from_axis_angle(DVec3::from_array(k), deg.to_radians()),
            DVec3::from_array(t),
        );
        Rigid { q, m, t }
    }

    /// The inverse motion, both ways: `Rᵀ (p - t)`.
    pub fn inverse(&self) -> Self {
        let m = self.m;
        let mt = [
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ];
        let t = [
            -(mt[0][0] * self.t[0] + mt[0][1] * self.t[1] + mt[0][2] * self.t[2]),
            -(mt[1][0] * self.t[0] + mt[1][1] * self.t[1] + mt[1][2] * self.t[2]),
            -(mt[2][0] * self.t[0] + mt[2][1] * self.t[1] + mt[2][2] * self.t[2]),
        ];
        Rigid {
            q: self.q.conjugate(),
            m: mt,
            t,
        }
    }

    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.vector(p);
        [r[0] + self.t[0], r[1] + self.t[1], r[2] + self.t[2]]
    }

    pub fn vector(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2],
            m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2],
            m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2],
        ]
    }
}

/// The spacing of f32 values at magnitude `a` (the ulp of `a`).
pub fn ulp32(a: f64) -> f64 {
    let a = (a.abs() as f32).max(f32::MIN_POSITIVE);
    f64::from(f32::from_bits(a.to_bits() + 1) - a)
}
