//! The textures of an upload: each (image, use) decoded once, and the decoded textures
//! kept between the uploads of one scene ([`TextureCache`]).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use tbn_core::{Scene, TextureRef};

use crate::RenderError;
use crate::prepare::TextureSlot;
use crate::textures::{self, TextureData};

/// How a texture is read, which decides how it is decoded and filtered into mips.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum TextureUse {
    /// sRGB colour.
    BaseColor,
    /// Linear vectors, read with three channels or two.
    Normal {
        /// Two channels, z rebuilt.
        two_channel: bool,
    },
}

/// Decoded textures with their mips, by image index and use, kept between the uploads of
/// one scene: preparing it again for another view decodes nothing twice. The keys are
/// image indices, so a cache belongs to one scene; start a new one when the scene's images
/// change.
#[derive(Default)]
pub struct TextureCache(Mutex<HashMap<(usize, TextureUse), Arc<TextureData>>>);

impl TextureCache {
    /// How many decoded textures it holds.
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |m| m.len())
    }

    /// Holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get(&self, key: (usize, TextureUse)) -> Option<Arc<TextureData>> {
        self.0.lock().ok()?.get(&key).cloned()
    }

    fn insert(&self, key: (usize, TextureUse), data: Arc<TextureData>) {
        if let Ok(mut m) = self.0.lock() {
            m.insert(key, data);
        }
    }
}

/// The textures of one upload: each (image, use) decoded once, from the cache when it
/// has it.
pub(crate) struct TextureTable<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) cache: &'a TextureCache,
    pub(crate) textures: Vec<Arc<TextureData>>,
    /// What each of `textures` is (see [`crate::PreparedScene`]'s `texture_names`).
    pub(crate) names: Vec<String>,
    pub(crate) positions: HashMap<(usize, TextureUse), usize>,
}

impl TextureTable<'_> {
    pub(crate) fn slot(
        &mut self,
        texture: &TextureRef,
        usage: TextureUse,
    ) -> Result<TextureSlot, RenderError> {
        let key = (texture.image, usage);
        let position = match self.positions.get(&key) {
            Some(&k) => k,
            None => {
                let data = match self.cache.get(key) {
                    Some(data) => data,
                    None => {
                        let img = self
                            .scene
                            .images
                            .get(texture.image)
                            .ok_or(RenderError::MissingImage(texture.image))?
                            .decode()?;
                        let data = Arc::new(match usage {
                            TextureUse::BaseColor => textures::base_color(&img),
                            TextureUse::Normal { two_channel } => {
                                textures::normal_map(&img, two_channel)
                            }
                        });
                        self.cache.insert(key, data.clone());
                        data
                    }
                };
                self.textures.push(data);
                let name = self
                    .scene
                    .images
                    .get(texture.image)
                    .and_then(|i| i.name.as_deref());
                self.names.push(match name {
                    Some(n) => format!("image {} ('{n}')", texture.image),
                    None => format!("image {}", texture.image),
                });
                self.positions.insert(key, self.textures.len() - 1);
                self.textures.len() - 1
            }
        };
        Ok(TextureSlot {
            texture: position,
            sampler: texture.sampler,
        })
    }
}
