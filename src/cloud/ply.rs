//! PLY (ASCII, binary little- and big-endian) through the `ply-rs-bw` crate, element by
//! element.
//!
//! This file provides `transform`: the header is parsed and written back by the crate
//! (comments, obj_info, element and property order kept), the `vertex` element is read in
//! chunks, its `x y z` (float or double) transformed and `nx ny nz` / `normal_x normal_y
//! normal_z` rotated; every other property and every other element (faces, edges, ...) is
//! written back as it was read, in the input's encoding.

use super::{CloudError, Counts, Job, Motion};
use glam::Vec3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, ElementDef, Encoding, Property, PropertyType, ScalarType};
use ply_rs_bw::writer::Writer;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// Which scalar type the positions are stored in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Precision {
    F32,
    F64,
}

/// The vertex element's layout, as far as the transform needs it.
struct Layout {
    precision: Precision,
    normal: Option<[String; 3]>,
}

pub(super) fn transform(job: Job<'_>, file: File) -> Result<Counts, CloudError> {
    let Job {
        input,
        tmp,
        motion,
        progress,
        ..
    } = job;
    let f = File::open(input).map_err(|e| CloudError::io(input, e))?;
    let mut reader = Reader::new(BufReader::with_capacity(1 << 16, f));
    let parser = Parser::<DefaultElement>::new();
    let header = parser
        .read_header(&mut reader)
        .map_err(|e| CloudError::malformed(input, format!("PLY header: {e}")))?;
    let vertex = header
        .elements
        .get("vertex")
        .ok_or_else(|| CloudError::malformed(input, "no `vertex` element"))?;
    let layout = layout(vertex, input)?;
    let total = vertex.count as u64;
    let writer = Writer::<DefaultElement>::new();
    let mut w = BufWriter::with_capacity(1 << 16, file);
    writer
        .write_header(&mut w, &header)
        .map_err(|e| CloudError::io(tmp, e))?;
    let mut io = ElementIo {
        parser: &parser,
        writer: &writer,
        encoding: header.encoding,
        line: String::new(),
    };
    let (mut done, mut chunks) = (0u64, 0u64);
    for (name, def) in &header.elements {
        if name != "vertex" {
            for i in 0..def.count {
                let e = io.read(&mut reader, def, input, i)?;
                io.write(&mut w, &e, def, tmp)?;
            }
            continue;
        }
        let chunk = motion.chunk.min(def.count).max(1);
        let mut rows: Vec<DefaultElement> = Vec::with_capacity(chunk);
        let mut cols = Columns::default();
        let mut i = 0;
        while i < def.count {
            let n = chunk.min(def.count - i);
            rows.clear();
            for k in 0..n {
                rows.push(io.read(&mut reader, def, input, i + k)?);
            }
            cols.transform(&mut rows, &layout, &motion, input, i)?;
            for e in &rows {
                io.write(&mut w, e, def, tmp)?;
            }
            i += n;
            done += n as u64;
            chunks += 1;
            progress(done, total);
        }
    }
    // Whatever follows the declared elements is copied as it is.
    std::io::copy(reader.get_mut(), &mut w).map_err(|e| CloudError::io(input, e))?;
    let file = w
        .into_inner()
        .map_err(|e| CloudError::io(tmp, e.into_error()))?;
    file.sync_all().map_err(|e| CloudError::io(tmp, e))?;
    Ok(Counts {
        points: done,
        chunks,
        normals: layout.normal.is_some(),
    })
}

/// Finds `x y z` (all float or all double) and the normals, if any.
fn layout(vertex: &ElementDef, path: &Path) -> Result<Layout, CloudError> {
    let scalar = |name: &str| -> Option<ScalarType> {
        match vertex.properties.get(name).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(t)) => Some(t.clone()),
            _ => None,
        }
    };
    let precision = match (scalar("x"), scalar("y"), scalar("z")) {
        (Some(ScalarType::Float), Some(ScalarType::Float), Some(ScalarType::Float)) => {
            Precision::F32
        }
        (Some(ScalarType::Double), Some(ScalarType::Double), Some(ScalarType::Double)) => {
            Precision::F64
        }
        (None, None, None) => {
            return Err(CloudError::malformed(path, "the vertex element has no x, y, z"))
        }
        _ => {
            return Err(CloudError::unsupported(
                path,
                "vertex x, y, z must be scalar and all float or all double",
            ))
        }
    };
    let mut normal = None;
    for names in [["nx", "ny", "nz"], ["normal_x", "normal_y", "normal_z"]] {
        let t: Vec<Option<ScalarType>> = names.iter().map(|n| scalar(n)).collect();
        let float = |t: &Option<ScalarType>| matches!(t, Some(ScalarType::Float | ScalarType::Double));
        if t.iter().all(float) {
            normal = Some(names.map(String::from));
            break;
        }
        if t.iter().any(Option::is_some) {
            return Err(CloudError::unsupported(
                path,
                format!("normals {names:?} must be three scalar floats or doubles"),
            ));
        }
    }
    Ok(Layout { precision, normal })
}

/// One element at a time, in the file's encoding.
struct ElementIo<'a> {
    parser: &'a Parser<DefaultElement>,
    writer: &'a Writer<DefaultElement>,
    encoding: Encoding,
    line: String,
}

impl ElementIo<'_> {
    fn read(
        &mut self,
        reader: &mut Reader<BufReader<File>>,
        def: &ElementDef,
        path: &Path,
        index: usize,
    ) -> Result<DefaultElement, CloudError> {
        let short = || {
            CloudError::truncated(
                path,
                format!(
                    "the header promises {} `{}` elements, the body ends at element {index}",
                    def.count, def.name
                ),
            )
        };
        let r = reader.get_mut();
        let got = match self.encoding {
            Encoding::Ascii => {
                self.line.clear();
                let k = r.read_line(&mut self.line).map_err(|e| CloudError::io(path, e))?;
                if k == 0 {
                    return Err(short());
                }
                self.parser.read_ascii_element(&self.line, def)
            }
            Encoding::BinaryLittleEndian => self.parser.read_little_endian_element(r, def),
            Encoding::BinaryBigEndian => self.parser.read_big_endian_element(r, def),
        };
        got.map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                short()
            } else {
                CloudError::malformed(path, format!("`{}` element {index}: {e}", def.name))
            }
        })
    }

    fn write(
        &self,
        w: &mut impl Write,
        e: &DefaultElement,
        def: &ElementDef,
        tmp: &Path,
    ) -> Result<(), CloudError> {
        let r = match self.encoding {
            Encoding::Ascii => self.writer.write_ascii_element(w, e, def),
            Encoding::BinaryLittleEndian => self.writer.write_little_endian_element(w, e, def),
            Encoding::BinaryBigEndian => self.writer.write_big_endian_element(w, e, def),
        };
        r.map(|_| ()).map_err(|e| CloudError::io(tmp, e))
    }
}

/// A chunk's columns, reused.
#[derive(Default)]
struct Columns {
    x32: [Vec<f32>; 3],
    x64: [Vec<f64>; 3],
    normals: Vec<Vec3>,
}

impl Columns {
    fn transform(
        &mut self,
        rows: &mut [DefaultElement],
        layout: &Layout,
        motion: &Motion,
        path: &Path,
        first: usize,
    ) -> Result<(), CloudError> {
        const XYZ: [&str; 3] = ["x", "y", "z"];
        let missing = |i: usize, name: &str| {
            CloudError::malformed(path, format!("vertex {}: no value for {name}", first + i))
        };
        match layout.precision {
            Precision::F32 => {
                for (k, name) in XYZ.iter().enumerate() {
                    let c = &mut self.x32[k];
                    c.clear();
                    for (i, e) in rows.iter().enumerate() {
                        match e.get(*name) {
                            Some(Property::Float(v)) => c.push(*v),
                            _ => return Err(missing(i, name)),
                        }
                    }
                }
                let [x, y, z] = &mut self.x32;
                motion.points_f32(x, y, z)?;
                for (k, name) in XYZ.iter().enumerate() {
                    for (i, e) in rows.iter_mut().enumerate() {
                        if let Some(slot) = e.get_mut(*name) {
                            *slot = Property::Float(self.x32[k][i]);
                        }
                    }
                }
            }
            Precision::F64 => {
                for (k, name) in XYZ.iter().enumerate() {
                    let c = &mut self.x64[k];
                    c.clear();
                    for (i, e) in rows.iter().enumerate() {
                        match e.get(*name) {
                            Some(Property::Double(v)) => c.push(*v),
                            _ => return Err(missing(i, name)),
                        }
                    }
                }
                let [x, y, z] = &mut self.x64;
                motion.points_f64(x, y, z)?;
                for (k, name) in XYZ.iter().enumerate() {
                    for (i, e) in rows.iter_mut().enumerate() {
                        if let Some(slot) = e.get_mut(*name) {
                            *slot = Property::Double(self.x64[k][i]);
                        }
                    }
                }
            }
        }
        if let Some(names) = &layout.normal {
            self.normals.clear();
            for (i, e) in rows.iter().enumerate() {
                let mut v = [0f32; 3];
                for (k, name) in names.iter().enumerate() {
                    v[k] = match e.get(name) {
                        Some(Property::Float(a)) => *a,
                        Some(Property::Double(a)) => *a as f32,
                        _ => return Err(missing(i, name)),
                    };
                }
                self.normals.push(Vec3::from_array(v));
            }
            motion.vectors_f32(&mut self.normals)?;
            for (i, e) in rows.iter_mut().enumerate() {
                for (k, name) in names.iter().enumerate() {
                    let v = self.normals[i][k];
                    let p = match e.get(name) {
                        Some(Property::Double(_)) => Property::Double(f64::from(v)),
                        _ => Property::Float(v),
                    };
                    if let Some(slot) = e.get_mut(name) {
                        *slot = p;
                    }
                }
            }
        }
        Ok(())
    }
}
