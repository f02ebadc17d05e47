//! Skinning an interleaved vertex buffer in place of a SoA copy (placeholder).
/// Index format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexFormat { /// u8
 U8, /// u16
 U16 }
/// Weight format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightFormat { /// f32
 F32, /// unorm8
 Unorm8, /// unorm16
 Unorm16 }
/// Layout.
#[derive(Clone, Copy, Debug)]
pub struct VertexLayout;
