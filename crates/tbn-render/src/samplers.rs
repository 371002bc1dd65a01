//! glTF samplers on the GPU: one wgpu sampler per distinct [`tbn_core::Sampler`] a scene
//! uses, made on first use and kept by the renderer.

use std::collections::HashMap;

use tbn_core::{Filter, Sampler, WrapMode};

/// Highest level of detail for a `minFilter` without mipmaps (`NEAREST`, `LINEAR`).
///
/// Clamping the LOD to 0 would make Vulkan (and WebGPU) pick the *magnification* filter for
/// every fragment, since the filter is chosen by the clamped LOD (λ ≤ 0 magnifies). 0.25
/// keeps minified fragments minified while nearest-mip selection still rounds every LOD up
/// to 0.5 down to level 0: the same emulation ANGLE uses for OpenGL ES's non-mipmapped
/// minification filters.
const NO_MIPS_LOD_MAX: f32 = 0.25;

fn address(w: WrapMode) -> wgpu::AddressMode {
    match w {
        WrapMode::Repeat => wgpu::AddressMode::Repeat,
        WrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        WrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

fn filter(f: Filter) -> wgpu::FilterMode {
    match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

/// The wgpu sampler that samples as `s` does in glTF, with the filters glTF leaves open
/// taken as [`Sampler::mag`] and [`Sampler::min`] choose them.
pub(crate) fn descriptor(s: &Sampler) -> wgpu::SamplerDescriptor<'static> {
    let min = s.min();
    let (mipmap_filter, lod_max_clamp) = match min.between_levels() {
        Some(Filter::Nearest) => (wgpu::MipmapFilterMode::Nearest, 32.0),
        Some(Filter::Linear) => (wgpu::MipmapFilterMode::Linear, 32.0),
        None => (wgpu::MipmapFilterMode::Nearest, NO_MIPS_LOD_MAX),
    };
    wgpu::SamplerDescriptor {
        label: Some("glTF sampler"),
        address_mode_u: address(s.wrap_s),
        address_mode_v: address(s.wrap_t),
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter(s.mag()),
        min_filter: filter(min.within_level()),
        mipmap_filter,
        lod_min_clamp: 0.0,
        lod_max_clamp,
        ..Default::default()
    }
}

/// The GPU samplers made so far, by value.
#[derive(Default)]
pub(crate) struct SamplerCache(HashMap<Sampler, wgpu::Sampler>);

impl SamplerCache {
    /// The GPU sampler for `s`, made the first time it is asked for.
    pub(crate) fn get(&mut self, device: &wgpu::Device, s: Sampler) -> wgpu::Sampler {
        self.0
            .entry(s)
            .or_insert_with(|| device.create_sampler(&descriptor(&s)))
            .clone()
    }

    /// How many distinct samplers exist.
    pub(crate) fn len(&self) -> usize {
        self.0.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tbn_core::MinFilter;

    #[test]
    fn gltf_defaults_repeat_with_trilinear_filtering() {
        let d = descriptor(&Sampler::default());
        assert_eq!(d.address_mode_u, wgpu::AddressMode::Repeat);
        assert_eq!(d.address_mode_v, wgpu::AddressMode::Repeat);
        assert_eq!(d.mag_filter, wgpu::FilterMode::Linear);
        assert_eq!(d.min_filter, wgpu::FilterMode::Linear);
        assert_eq!(d.mipmap_filter, wgpu::MipmapFilterMode::Linear);
        assert!(d.lod_max_clamp >= 16.0);
    }

    #[test]
    fn wrap_modes_follow_s_and_t() {
        let d = descriptor(&Sampler {
            wrap_s: WrapMode::MirroredRepeat,
            wrap_t: WrapMode::ClampToEdge,
            ..Default::default()
        });
        assert_eq!(d.address_mode_u, wgpu::AddressMode::MirrorRepeat);
        assert_eq!(d.address_mode_v, wgpu::AddressMode::ClampToEdge);
    }

    #[test]
    fn min_filters_without_mipmaps_sample_level_zero_only() {
        for (min, within) in [
            (MinFilter::Nearest, wgpu::FilterMode::Nearest),
            (MinFilter::Linear, wgpu::FilterMode::Linear),
        ] {
            let d = descriptor(&Sampler {
                min_filter: Some(min),
                mag_filter: Some(Filter::Nearest),
                ..Default::default()
            });
            assert_eq!(d.min_filter, within);
            assert_eq!(d.mag_filter, wgpu::FilterMode::Nearest);
            assert_eq!(d.mipmap_filter, wgpu::MipmapFilterMode::Nearest);
            // Nearest-mip selection rounds every LOD up to 0.5 to level 0.
            assert!(d.lod_max_clamp > 0.0 && d.lod_max_clamp < 0.5);
        }
        let d = descriptor(&Sampler {
            min_filter: Some(MinFilter::LinearMipmapNearest),
            ..Default::default()
        });
        assert_eq!(d.min_filter, wgpu::FilterMode::Linear);
        assert_eq!(d.mipmap_filter, wgpu::MipmapFilterMode::Nearest);
        let d = descriptor(&Sampler {
            min_filter: Some(MinFilter::NearestMipmapLinear),
            ..Default::default()
        });
        assert_eq!(d.min_filter, wgpu::FilterMode::Nearest);
        assert_eq!(d.mipmap_filter, wgpu::MipmapFilterMode::Linear);
    }
}
