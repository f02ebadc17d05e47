//! The scalar algebra of the source document: no batches, no `unsafe`.

pub mod dual;
pub mod dual_quat;
pub mod dual_quat_construction;
pub mod dual_quat_interpolation;
pub mod dual_vec;
pub mod line;
pub mod matrix;
pub mod quat;
pub mod screw;
pub mod traits;
pub mod twist;
