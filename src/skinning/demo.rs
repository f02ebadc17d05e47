//! The built-in test mesh: a cylinder of 3 joints whose middle joint twists and bends, the
//! classic case where LBS collapses ("candy wrapper") and DQS keeps the volume.

use super::Skin;
use crate::error::Error;
use glam::{Affine3A, Quat, Vec3};

/// Radius of the cylinder.
pub const RADIUS: f32 = 1.0;
/// Length of the cylinder, along +Y from the origin.
pub const LENGTH: f32 = 6.0;
/// Where joints 0, 1, 2 sit on the axis in the bind pose.
pub const JOINT_Y: [f32; 3] = [0.0, 2.0, 4.0];

/// A cylinder mesh with its skinning data (2 influences a vertex, u8 indices, f32 weights).
#[derive(Clone, Debug)]
pub struct Cylinder {
    /// Bind-pose positions: ring `r`, segment `s` at index `r * segments + s`.
    pub positions: Vec<Vec3>,
    /// Bind-pose normals (radial).
    pub normals: Vec<Vec3>,
    /// Joint indices per vertex.
    pub joints: Vec<[u8; 4]>,
    /// Weights per vertex (sum 1).
    pub weights: Vec<[f32; 4]>,
    /// Triangles (indices into `positions`), the side wall only.
    pub triangles: Vec<[u32; 3]>,
    /// Rings along the axis.
    pub rings: usize,
    /// Vertices per ring.
    pub segments: usize,
}

/// The cylinder with `rings` rings (at least 2) of `segments` vertices. Vertices below
/// `y = 1` follow joint 0 only, above `y = 3` joint 1 only (joint 2 continues it rigidly
/// from `y = 4`, blended over `[3.5, 4.5]`), and between them the weight of joint 1 rises
/// linearly: the region where the two skinning methods differ.
#[must_use]
pub fn cylinder(rings: usize, segments: usize) -> Cylinder {
    let rings = rings.max(2);
    let mut c = Cylinder {
        positions: Vec::new(),
        normals: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        triangles: Vec::new(),
        rings,
        segments,
    };
    for r in 0..rings {
        let y = LENGTH * r as f32 / (rings - 1) as f32;
        let (j, w) = if y < 3.5 {
            let w1 = ((y - 1.0) / 2.0).clamp(0.0, 1.0);
            ([0u8, 1, 0, 0], [1.0 - w1, w1, 0.0, 0.0])
        } else {
            let w2 = (y - 3.5).clamp(0.0, 1.0);
            ([1u8, 2, 0, 0], [1.0 - w2, w2, 0.0, 0.0])
        };
        for s in 0..segments {
            let a = core::f32::consts::TAU * s as f32 / segments as f32;
            let (sa, ca) = a.sin_cos();
            c.positions.push(Vec3::new(RADIUS * ca, y, RADIUS * sa));
            c.normals.push(Vec3::new(ca, 0.0, sa));
            c.joints.push(j);
            c.weights.push(w);
        }
    }
    for r in 0..rings - 1 {
        for s in 0..segments {
            let a = (r * segments + s) as u32;
            let b = (r * segments + (s + 1) % segments) as u32;
            let (c2, d) = (a + segments as u32, b + segments as u32);
            c.triangles.push([a, c2, b]);
            c.triangles.push([b, c2, d]);
        }
    }
    c
}

impl Cylinder {
    /// The skin (2 influences, palette of 3 joints).
    pub fn skin(&self) -> Result<Skin, Error> {
        Skin::builder(&self.positions)
            .normals(&self.normals)
            .joints_u8(&self.joints)
            .weights_f32(&self.weights)
            .influences(2)
            .build(3)
    }
}

/// The joint matrices `M_j = G_j · IBM_j` of the pose where joint 1 twists by `twist_deg`
/// about the cylinder's axis and then bends by `bend_deg` about +Z; joint 2 follows joint 1
/// rigidly; joint 0 stays put.
#[must_use]
pub fn cylinder_pose(twist_deg: f32, bend_deg: f32) -> [Affine3A; 3] {
    let local1 = Quat::from_rotation_z(bend_deg.to_radians())
        * Quat::from_rotation_y(twist_deg.to_radians());
    let g0 = Affine3A::IDENTITY;
    let g1 = Affine3A::from_rotation_translation(local1, Vec3::new(0.0, JOINT_Y[1], 0.0));
    let g2 = g1 * Affine3A::from_translation(Vec3::new(0.0, JOINT_Y[2] - JOINT_Y[1], 0.0));
    let ibm = |y: f32| Affine3A::from_translation(Vec3::new(0.0, -y, 0.0));
    [
        g0 * ibm(JOINT_Y[0]),
        g1 * ibm(JOINT_Y[1]),
        g2 * ibm(JOINT_Y[2]),
    ]
}
