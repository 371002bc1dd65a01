//! The T/B/N line overlay: one line-list vertex (position, colour) per line end, built on
//! the CPU from each GPU vertex's frame.

use glam::{Vec3, Vec4};

use crate::options::LineOptions;

/// Bytes of one line vertex: position (3 floats) and colour (4 floats).
pub(crate) const LINE_VERTEX_BYTES: u64 = 28;

/// The T/B/N line vertices (position, colour) of one primitive's frames.
#[must_use]
pub fn line_vertices(
    frames: &[(Vec3, Vec3, Vec4)],
    options: &LineOptions,
    length: f32,
) -> Vec<[f32; 7]> {
    let mut out = Vec::new();
    for (p, n, t) in frames.iter().step_by(options.every.max(1)) {
        let mirrored = options.handedness && t.w < 0.0;
        let tt = t.truncate();
        // glTF: bitangent = cross(N, T.xyz) * w.
        let b = n.cross(tt) * t.w;
        // Lifted off the surface a little, so lines lying in it are not lost to the depth
        // test (depth bias does not apply to lines).
        let p = *p + *n * (length * 0.02);
        let mut push = |dir: Vec3, colour: [f32; 4]| {
            let e = p + dir * length;
            out.push([p.x, p.y, p.z, colour[0], colour[1], colour[2], colour[3]]);
            out.push([e.x, e.y, e.z, colour[0], colour[1], colour[2], colour[3]]);
        };
        if options.tangent {
            push(
                tt,
                if mirrored {
                    [1.0, 0.0, 1.0, 1.0]
                } else {
                    [1.0, 0.1, 0.1, 1.0]
                },
            );
        }
        if options.bitangent {
            push(
                b,
                if mirrored {
                    [1.0, 0.9, 0.0, 1.0]
                } else {
                    [0.1, 1.0, 0.1, 1.0]
                },
            );
        }
        if options.normal {
            push(*n, [0.2, 0.4, 1.0, 1.0]);
        }
    }
    out
}

/// What a primitive's line buffer was built for: the options that change its vertices,
/// and the length in world units (as bits, so the key is `Eq`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LineKey {
    tangent: bool,
    bitangent: bool,
    normal: bool,
    length_bits: u32,
    every: usize,
    handedness: bool,
}

impl LineKey {
    /// The key of `o` drawn `length` long.
    pub(crate) fn new(o: &LineOptions, length: f32) -> Self {
        LineKey {
            tangent: o.tangent,
            bitangent: o.bitangent,
            normal: o.normal,
            length_bits: length.to_bits(),
            every: o.every,
            handedness: o.handedness,
        }
    }
}
