//! Skinning: linear-blend (LBS) and dual-quaternion (DQS, Kavan's DLB) skinning of meshes.
//!
//! - [`Skin`] (`skin.rs`): bind-pose positions, optional normals, 1 to 8 influences per vertex
//!   (u8 or u16 joint indices; f32, unorm8 or unorm16 weights) in SoA, validated once.
//! - [`MatrixPalette`], [`DqPalette`] (`palette.rs`): joint matrices for LBS; unit dual
//!   quaternions and uniform scales for DQS (from matrices by the polar decomposition).
//! - [`Engine::skin_lbs`](crate::Engine::skin_lbs), [`Engine::skin_dqs`](crate::Engine::skin_dqs)
//!   (`engine.rs`) and the interleaved entry points (`interleaved.rs`).
//! - [`OutputLayout`], [`BatchItem`] (`output.rs`): skinning from the read-only bind data
//!   into a caller's vertex buffer (positions, normals, tangents at their own offsets and
//!   stride), one instance or many in one call.
//! - `kernel.rs`: both kernels written once over the lane trait; `reference.rs`: the oracle.
//! - [`Skeleton`], [`Trs`], [`blend_poses`] (`pose.rs`): the pose pipeline in caller-owned
//!   buffers (local pose, model space, palettes updated in place), no allocation a frame.
//! - [`gltf`] (feature `gltf`): skinned meshes and animations of glTF 2.0 files.
//! - [`demo`]: the twisted cylinder of the example and the tests.

pub mod demo;
mod engine;
#[cfg(feature = "gltf")]
pub mod gltf;
#[cfg(feature = "gltf")]
mod gltf_accessors;
#[cfg(feature = "gltf")]
mod gltf_mesh;
pub mod interleaved;
pub(crate) mod kernel;
mod output;
mod palette;
mod pose;
mod reference;
mod skin;
pub mod validate;

pub use interleaved::{IndexFormat, VertexLayout, WeightFormat};
pub use output::{BatchItem, OutputLayout};
pub use palette::{DqPalette, MatrixPalette, JOINT_TOLERANCE};
pub use pose::{blend_poses, BlendLayer, PaletteItem, Skeleton, Trs};
pub use skin::{JointIndices, Skin, SkinBuilder, Weights, MAX_INFLUENCES};
