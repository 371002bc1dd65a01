//! The seam doctor: where a normal map's shading breaks across UV seams, by how much, and
//! why.
//!
//! Every seam or mirror edge ([`edges`](self) documents which) is sampled at K points, K
//! growing with the edge's length in texels ([`SeamOptions::samples_per_texel`], capped at
//! [`SeamOptions::max_samples`]). At each point both sides are shaded exactly as
//! tbn-render shades them ([`shading`], [`sampling`]): that side's UV, the normal texture
//! with its transform, sampler, scale and green convention, the filtered texel, and that
//! side's interpolated frame. The **jump** is the angle between the two shaded normals: a
//! bake that matches the tangents gives ≈ 0, up to filtering and 8-bit quantisation.
//!
//! Edges form chains ([`SeamChain`]). A chain is visible when its 95th-percentile jump
//! reaches [`SeamOptions::visible_deg`] ([`VISIBLE_JUMP_DEG`] by default); visible chains
//! rank first, by how much of their length shows the jump (a long crease before a speck),
//! then the others by their p95 jump. Each visible chain is
//! measured again under each change of [`Cause::TRIED`], and the change that removes most
//! of its jump is named ([`causes::decide`]).

pub mod causes;
mod edges;
pub mod sampling;
#[cfg(feature = "decode")]
pub mod scene;
pub mod shading;

use glam::{Vec2, Vec3, Vec4};

pub use causes::Cause;
pub use sampling::NormalMap;

use crate::diagnostics::angle_deg;
use crate::error::{MeshError, TangentError};
use crate::mesh::Primitive;
use crate::normal_map_convention::GreenGuess;
use shading::{VertexFrame, shade};

/// The jump above which a seam is reported as visibly broken, degrees: about what a
/// Lambert-lit surface shows as a crease.
pub const VISIBLE_JUMP_DEG: f32 = 5.0;

/// The default [`SeamOptions::crease_deg`]: Blender's and most exporters' auto-smooth
/// angle, beyond which modellers split normals on purpose.
pub const CREASE_DEG: f32 = 30.0;

/// How finely seams are sampled and what counts as visible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeamOptions {
    /// Samples per texel of edge length (the longer of its two sides in the texture).
    pub samples_per_texel: f32,
    /// Most samples on one edge.
    pub max_samples: u32,
    /// A chain whose p95 jump reaches this many degrees is visible and gets a cause.
    pub visible_deg: f32,
    /// A seam edge whose two triangles' planes are at least this many degrees apart and
    /// whose normals are split is a hard crease of the model, which shades with a jump by
    /// design: it is counted ([`SeamReport::crease_edges`]), not measured.
    pub crease_deg: f32,
}

impl Default for SeamOptions {
    fn default() -> Self {
        SeamOptions {
            samples_per_texel: 1.0,
            max_samples: 32,
            visible_deg: VISIBLE_JUMP_DEG,
            crease_deg: CREASE_DEG,
        }
    }
}

/// Why a seam could not be measured.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SeamError {
    /// The texel buffer does not hold `width · height` RGBA8 texels.
    #[error("a {width}×{height} normal map needs {} bytes of RGBA8, got {bytes}", *width as usize * *height as usize * 4)]
    MapSize {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Bytes given.
        bytes: usize,
    },
    /// Not one frame per corner.
    #[error("{frames} tangent frames given for {corners} corners")]
    FrameCount {
        /// Frames given.
        frames: usize,
        /// Corners (indices).
        corners: usize,
    },
    /// The primitive lacks the normal texture's UV set.
    #[error("the normal texture reads TEXCOORD_{0}, which the primitive does not have")]
    MissingUvSet(usize),
    /// The primitive is malformed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// MikkTSpace (for the tangent counterfactual) failed.
    #[error(transparent)]
    Tangents(#[from] TangentError),
}

/// Jump statistics over samples, degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Jump {
    /// Largest.
    pub max_deg: f32,
    /// 95th percentile.
    pub p95_deg: f32,
    /// Mean.
    pub mean_deg: f32,
}

impl Jump {
    /// Statistics of the finite values of `jumps` (all zero when there are none).
    #[must_use]
    pub fn of(jumps: impl IntoIterator<Item = f32>) -> Jump {
        let mut v: Vec<f32> = jumps.into_iter().filter(|j| j.is_finite()).collect();
        if v.is_empty() {
            return Jump::default();
        }
        v.sort_by(f32::total_cmp);
        let p95 = v[((v.len() - 1) as f64 * 0.95).round() as usize];
        Jump {
            max_deg: v[v.len() - 1],
            p95_deg: p95,
            mean_deg: v.iter().map(|&j| f64::from(j)).sum::<f64>() as f32 / v.len() as f32,
        }
    }
}

/// One seam edge: its two sides as (triangle, local edge k, from corner k to k + 1 of
/// that triangle, either direction), and its jump.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SeamEdge {
    /// The two triangles.
    pub triangles: [u32; 2],
    /// Side 0's corners (positions in the index list) at the edge's two ends, and side 1's
    /// at the same ends.
    pub corners: [[u32; 2]; 2],
    /// The two triangles' UV orientations differ (a mirror line).
    pub mirror: bool,
    /// Length in object space.
    pub length: f32,
    /// Samples taken.
    pub samples: u32,
    /// Jump over its samples.
    pub jump: Jump,
}

/// A chain of seam edges, from junction to junction.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SeamChain {
    /// Its edges.
    pub edges: Vec<SeamEdge>,
    /// Jump over all its samples.
    pub jump: Jump,
    /// Summed edge length, object space.
    pub length: f32,
    /// How much of that length shows the jump: each edge's length times the share of its
    /// samples whose jump reaches [`SeamOptions::visible_deg`].
    pub visible_length: f32,
    /// The UV islands on its two sides (as numbered by [`crate::diagnostics`]).
    pub islands: Vec<u32>,
    /// Some edge is a mirror line.
    pub mirror: bool,
    /// The jump of the interpolated vertex normals alone, without the map: what the split
    /// normals contribute.
    pub normal_jump: Jump,
    /// The jump under each change tried ([`Cause::TRIED`]); empty when the chain is not
    /// visible.
    pub counterfactuals: Vec<(Cause, Jump)>,
    /// The likely cause, when the chain is visible.
    pub cause: Option<Cause>,
}

impl SeamChain {
    /// The chain's triangles (both sides), each once.
    #[must_use]
    pub fn triangles(&self) -> Vec<u32> {
        let mut t: Vec<u32> = self.edges.iter().flat_map(|e| e.triangles).collect();
        t.sort_unstable();
        t.dedup();
        t
    }
}

/// The seams of one primitive.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SeamReport {
    /// Chains, visible ones first by visible length, then by p95 jump.
    pub chains: Vec<SeamChain>,
    /// Samples taken.
    pub samples: usize,
    /// Samples where a side had no shaded normal (a zero tangent or texel); left out of
    /// the statistics.
    pub unshaded_samples: usize,
    /// Edges shared by more than two triangles, not measured.
    pub non_manifold_edges: usize,
    /// Seam edges on hard creases of the model (see [`SeamOptions::crease_deg`]), not
    /// measured.
    pub crease_edges: usize,
    /// The visibility threshold used, degrees.
    pub visible_deg: f32,
}

impl SeamReport {
    /// The chains at or above the visibility threshold.
    pub fn visible(&self) -> impl Iterator<Item = &SeamChain> {
        self.chains
            .iter()
            .filter(|c| c.jump.p95_deg >= self.visible_deg)
    }
}

/// What [`measure`] reads: a primitive, its frames one per corner (as rendered), the UV set
/// and the normal map.
#[derive(Clone, Copy, Debug)]
pub struct SeamInput<'a> {
    /// The geometry.
    pub primitive: &'a Primitive,
    /// The UV set the normal texture samples.
    pub uv_set: usize,
    /// The tangent frame of every corner (glTF convention), as the renderer draws them.
    pub frames: &'a [Vec4],
    /// The normal map.
    pub map: NormalMap<'a>,
}

/// One way of shading both sides: the frames in use or changed ones.
#[derive(Clone, Copy)]
struct Scenario<'a> {
    frames: &'a [Vec4],
    flip_green: bool,
    negate_w: bool,
    weld_normals: bool,
    carry_texels: bool,
    flat_texels: bool,
}

struct Context<'a> {
    input: &'a SeamInput<'a>,
    uvs: &'a [Vec2],
    found: Vec<edges::Found>,
    /// Per edge, where its samples start in the flat sample arrays, and how many.
    offsets: Vec<(usize, u32)>,
}

/// Measures every seam of a primitive. See the [module](self) for what is measured.
///
/// # Errors
/// [`SeamError`] naming what is missing or malformed.
pub fn measure(input: &SeamInput<'_>, options: &SeamOptions) -> Result<SeamReport, SeamError> {
    let p = input.primitive;
    p.validate()?;
    let uvs = p
        .uvs(input.uv_set)
        .ok_or(SeamError::MissingUvSet(input.uv_set))?;
    if input.frames.len() != p.indices.len() {
        return Err(SeamError::FrameCount {
            frames: input.frames.len(),
            corners: p.indices.len(),
        });
    }
    let uvs_up: Vec<Vec2> = uvs.iter().map(|&uv| p.uv_convention.to_v_up(uv)).collect();
    let mesh = edges::Mesh {
        positions: &p.positions,
        normals: &p.normals,
        indices: &p.indices,
        uvs_up: &uvs_up,
        frames: input.frames,
    };
    let (found, passed) = edges::find(&mesh, options.crease_deg);
    let mut ctx = Context {
        input,
        uvs,
        offsets: Vec::with_capacity(found.len()),
        found,
    };
    let mut total = 0usize;
    for f in &ctx.found {
        let k = sample_count(input, uvs, f, options);
        ctx.offsets.push((total, k));
        total += k as usize;
    }
    let in_use = Scenario {
        frames: input.frames,
        flip_green: input.map.flip_green,
        negate_w: false,
        weld_normals: false,
        carry_texels: false,
        flat_texels: false,
    };
    let baseline = jumps(&ctx, in_use, None);
    let normals_only = jumps(
        &ctx,
        Scenario {
            flat_texels: true,
            ..in_use
        },
        None,
    );
    let layout = crate::diagnostics::uv_layout::read(&p.positions, &p.indices, Some(&uvs_up));
    let mut chains: Vec<(SeamChain, Vec<usize>)> = edges::chains(&ctx.found)
        .into_iter()
        .map(|members| {
            let jumps = (&baseline[..], &normals_only[..]);
            let c = chain(
                &ctx,
                &members,
                jumps,
                &layout.triangle_island,
                options.visible_deg,
            );
            (c, members)
        })
        .collect();
    chains.sort_by(|a, b| rank(&a.0, &b.0, options.visible_deg));
    diagnose(&ctx, &mut chains, in_use, options)?;
    // What no change explains, a flipped UV triangle on the chain does.
    for (c, _) in &mut chains {
        if c.cause == Some(Cause::Unexplained)
            && c.triangles()
                .iter()
                .any(|t| layout.flipped.binary_search(t).is_ok())
        {
            c.cause = Some(Cause::FlippedUvTriangle);
        }
    }
    let chains = chains.into_iter().map(|(c, _)| c).collect();
    Ok(SeamReport {
        chains,
        samples: total,
        unshaded_samples: baseline.iter().filter(|j| !j.is_finite()).count(),
        non_manifold_edges: passed.non_manifold,
        crease_edges: passed.creases,
        visible_deg: options.visible_deg,
    })
}

/// The ranking of [`SeamReport::chains`]: visible chains before the others, by visible
/// length; the others (and ties) by p95 jump. `Less` puts `a` first.
#[must_use]
pub fn rank(a: &SeamChain, b: &SeamChain, visible_deg: f32) -> std::cmp::Ordering {
    rank_scaled((a, 1.0), (b, 1.0), visible_deg)
}

/// [`rank`] of chains of different primitives, each with the factor that makes its
/// lengths world lengths.
#[must_use]
pub fn rank_scaled(
    (a, a_scale): (&SeamChain, f32),
    (b, b_scale): (&SeamChain, f32),
    visible_deg: f32,
) -> std::cmp::Ordering {
    let key = |c: &SeamChain, scale: f32| {
        let visible = c.jump.p95_deg >= visible_deg;
        (
            visible,
            if visible {
                c.visible_length * scale
            } else {
                0.0
            },
        )
    };
    let ((va, la), (vb, lb)) = (key(a, a_scale), key(b, b_scale));
    vb.cmp(&va)
        .then(lb.total_cmp(&la))
        .then(b.jump.p95_deg.total_cmp(&a.jump.p95_deg))
}

/// K for one edge: its longer side's length in texels times the density, at least 1.
fn sample_count(input: &SeamInput<'_>, uvs: &[Vec2], f: &edges::Found, o: &SeamOptions) -> u32 {
    let conv = input.primitive.uv_convention;
    let idx = &input.primitive.indices;
    let texels = f
        .sides
        .iter()
        .map(|s| {
            let [a, b] = s.corners.map(|c| {
                let uv = input.map.texture_uv(uvs[idx[c] as usize], conv);
                input.map.texels(uv)
            });
            (b - a).length()
        })
        .fold(0.0f32, f32::max);
    let k = (texels * o.samples_per_texel).ceil();
    if k.is_finite() {
        (k as u32).clamp(1, o.max_samples.max(1))
    } else {
        1
    }
}

/// Every sample's jump under a scenario, degrees (NaN where a side has no shaded normal,
/// and on the edges `only` leaves out).
fn jumps(ctx: &Context<'_>, sc: Scenario<'_>, only: Option<&[bool]>) -> Vec<f32> {
    let p = ctx.input.primitive;
    let map = &ctx.input.map;
    let total = ctx.offsets.last().map_or(0, |&(o, k)| o + k as usize);
    let mut out = vec![f32::NAN; total];
    for (e, (f, &(offset, k))) in ctx.found.iter().zip(&ctx.offsets).enumerate() {
        if only.is_some_and(|only| !only[e]) {
            continue;
        }
        let frames = f.sides.map(|side| {
            [0, 1].map(|end| {
                let c = side.corners[end];
                let mut n = p.normals[p.indices[c] as usize];
                if sc.weld_normals {
                    // Both sides' normals at this end, averaged.
                    let both = f
                        .sides
                        .map(|s| p.normals[p.indices[s.corners[end]] as usize]);
                    n = (both[0] + both[1]).try_normalize().unwrap_or(n);
                }
                let mut t = sc.frames[c];
                if sc.negate_w {
                    t.w = -t.w;
                }
                VertexFrame::new(n, t)
            })
        });
        for i in 0..k {
            let s = (i as f32 + 0.5) / k as f32;
            let uv = f.sides.map(|side| {
                let [a, b] = side.corners.map(|c| ctx.uvs[p.indices[c] as usize]);
                a.lerp(b, s)
            });
            let texel = |side: usize| -> Option<Vec3> {
                if sc.flat_texels {
                    return Some(Vec3::Z);
                }
                map.normal(uv[side], p.uv_convention, sc.flip_green)
            };
            let t0 = texel(0);
            let t1 = if sc.carry_texels {
                t0.map(|t| (f.carry * t.truncate()).extend(t.z))
            } else {
                texel(1)
            };
            let shaded = |side: usize, t: Option<Vec3>| {
                t.and_then(|t| shade(&frames[side][0], &frames[side][1], s, t))
            };
            if let (Some(a), Some(b)) = (shaded(0, t0), shaded(1, t1)) {
                out[offset + i as usize] = angle_deg(a, b);
            }
        }
    }
    out
}

fn samples_of<'a>(
    ctx: &'a Context<'_>,
    members: &'a [usize],
    all: &'a [f32],
) -> impl Iterator<Item = f32> + 'a {
    members.iter().flat_map(move |&e| {
        let (o, k) = ctx.offsets[e];
        all[o..o + k as usize].iter().copied()
    })
}

fn chain(
    ctx: &Context<'_>,
    members: &[usize],
    (baseline, normals_only): (&[f32], &[f32]),
    triangle_island: &[u32],
    visible_deg: f32,
) -> SeamChain {
    let p = ctx.input.primitive;
    let edges: Vec<SeamEdge> = members
        .iter()
        .map(|&e| {
            let f = &ctx.found[e];
            let (o, k) = ctx.offsets[e];
            let [a, b] = f.sides[0]
                .corners
                .map(|c| p.positions[p.indices[c] as usize]);
            SeamEdge {
                triangles: f.sides.map(|s| s.triangle),
                corners: f.sides.map(|s| s.corners.map(|c| c as u32)),
                mirror: f.mirror,
                length: (b - a).length(),
                samples: k,
                jump: Jump::of(baseline[o..o + k as usize].iter().copied()),
            }
        })
        .collect();
    let mut islands: Vec<u32> = edges
        .iter()
        .flat_map(|e| e.triangles)
        .filter_map(|t| triangle_island.get(t as usize).copied())
        .collect();
    islands.sort_unstable();
    islands.dedup();
    SeamChain {
        jump: Jump::of(samples_of(ctx, members, baseline)),
        normal_jump: Jump::of(samples_of(ctx, members, normals_only)),
        length: edges.iter().map(|e| e.length).sum(),
        visible_length: members
            .iter()
            .zip(&edges)
            .map(|(&m, e)| {
                let (o, k) = ctx.offsets[m];
                let shows = baseline[o..o + k as usize]
                    .iter()
                    .filter(|&&j| j >= visible_deg);
                e.length * shows.count() as f32 / k.max(1) as f32
            })
            .sum(),
        mirror: edges.iter().any(|e| e.mirror),
        islands,
        edges,
        counterfactuals: Vec::new(),
        cause: None,
    }
}

/// Gives every visible chain its counterfactual jumps and its cause.
fn diagnose(
    ctx: &Context<'_>,
    chains: &mut [(SeamChain, Vec<usize>)],
    in_use: Scenario<'_>,
    options: &SeamOptions,
) -> Result<(), SeamError> {
    let visible = |c: &SeamChain| c.jump.p95_deg >= options.visible_deg;
    let mut only = vec![false; ctx.found.len()];
    for (_, members) in chains.iter().filter(|(c, _)| visible(c)) {
        for &e in members {
            only[e] = true;
        }
    }
    if !only.contains(&true) {
        return Ok(());
    }
    let p = ctx.input.primitive;
    let mikk = crate::generate_corners(p.view(ctx.input.uv_set))?.tangents;
    let scenario = |cause| match cause {
        Cause::Tangents => Scenario {
            frames: &mikk,
            ..in_use
        },
        Cause::GreenConvention => Scenario {
            flip_green: !in_use.flip_green,
            ..in_use
        },
        Cause::UvOrigin => Scenario {
            negate_w: true,
            ..in_use
        },
        Cause::SplitNormals => Scenario {
            weld_normals: true,
            ..in_use
        },
        Cause::Texture | Cause::FlippedUvTriangle | Cause::Unexplained => Scenario {
            carry_texels: true,
            ..in_use
        },
    };
    // Only the visible chains' edges are measured again.
    let all: Vec<Vec<f32>> = Cause::TRIED
        .iter()
        .map(|&cause| jumps(ctx, scenario(cause), Some(&only)))
        .collect();
    let green_contradicts = match ctx.input.map.green_guess {
        GreenGuess::Down => !in_use.flip_green,
        GreenGuess::Up => in_use.flip_green,
        GreenGuess::Unclear => false,
    };
    for (c, members) in chains.iter_mut().filter(|(c, _)| visible(c)) {
        c.counterfactuals = Cause::TRIED
            .into_iter()
            .zip(&all)
            .map(|(cause, j)| (cause, Jump::of(samples_of(ctx, members, j))))
            .collect();
        c.cause = Some(causes::decide(
            &c.jump,
            &c.counterfactuals,
            green_contradicts,
        ));
    }
    Ok(())
}
