//! Editing a glTF document in place: new data appended to one buffer, new buffer views and
//! accessors appended to their arrays, and the accessors and views a fix left without a
//! reference removed, with every reference to the later ones renumbered. Nothing else in
//! the JSON is touched.

use serde_json::{Map, Value, json};

/// A walk over one kind of index reference in a document ([`accessor_refs`], [`view_refs`]).
pub(crate) type Refs = fn(&mut Map<String, Value>, &mut dyn FnMut(&mut Value));

/// `ARRAY_BUFFER` and `ELEMENT_ARRAY_BUFFER`, the bufferView targets of vertex attributes
/// and of indices.
pub(crate) const ARRAY_BUFFER: u32 = 34962;
pub(crate) const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// The document being edited, and the buffer that receives new data.
pub(crate) struct Editor {
    /// The JSON, edited in place.
    pub(crate) root: Map<String, Value>,
    /// The buffer new data goes into.
    pub(crate) main: usize,
    /// Its bytes: the original ones, then what was appended.
    pub(crate) main_bytes: Vec<u8>,
}

impl Editor {
    /// The top-level array `key`, created when absent.
    pub(crate) fn array(&mut self, key: &str) -> &mut Vec<Value> {
        let slot = self
            .root
            .entry(key.to_owned())
            .or_insert_with(|| Value::Array(Vec::new()));
        if !slot.is_array() {
            *slot = Value::Array(Vec::new());
        }
        match slot {
            Value::Array(a) => a,
            _ => unreachable!("made an array above"),
        }
    }

    /// Appends `bytes` to the main buffer at a 4-byte boundary; returns their offset.
    fn append(&mut self, bytes: &[u8]) -> usize {
        while !self.main_bytes.len().is_multiple_of(4) {
            self.main_bytes.push(0);
        }
        let offset = self.main_bytes.len();
        self.main_bytes.extend_from_slice(bytes);
        offset
    }

    /// A new buffer view of `bytes` in the main buffer, for vertex data or indices
    /// (`target`) or for anything else (`None`: images); returns its index.
    pub(crate) fn add_view(
        &mut self,
        bytes: &[u8],
        stride: Option<usize>,
        target: Option<u32>,
    ) -> usize {
        let offset = self.append(bytes);
        let mut view = json!({
            "buffer": self.main,
            "byteOffset": offset,
            "byteLength": bytes.len(),
        });
        if let Some(s) = stride {
            view["byteStride"] = s.into();
        }
        if let Some(t) = target {
            view["target"] = t.into();
        }
        let views = self.array("bufferViews");
        views.push(view);
        views.len() - 1
    }

    /// A new accessor; returns its index.
    pub(crate) fn add_accessor(&mut self, accessor: Value) -> usize {
        let accessors = self.array("accessors");
        accessors.push(accessor);
        accessors.len() - 1
    }

    /// A new FLOAT vertex-attribute accessor of type `ty` (`"VEC2"` …) over `floats`,
    /// `dims` per element, in a new view; returns its index.
    pub(crate) fn add_floats(&mut self, floats: &[f32], ty: &str, dims: usize) -> usize {
        let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.add_view(&bytes, None, Some(ARRAY_BUFFER));
        self.add_accessor(json!({
            "bufferView": view,
            "componentType": 5126,
            "count": floats.len() / dims.max(1),
            "type": ty,
        }))
    }

    /// A new index accessor for `indices`: UNSIGNED_SHORT when every index fits, else
    /// UNSIGNED_INT.
    pub(crate) fn add_indices(&mut self, indices: &[u32]) -> usize {
        let max = indices.iter().copied().max().unwrap_or(0);
        let (bytes, component): (Vec<u8>, u32) = if max < u32::from(u16::MAX) {
            (
                indices
                    .iter()
                    .flat_map(|&i| (i as u16).to_le_bytes())
                    .collect(),
                5123,
            )
        } else {
            (
                indices.iter().flat_map(|&i| i.to_le_bytes()).collect(),
                5125,
            )
        };
        let view = self.add_view(&bytes, None, Some(ELEMENT_ARRAY_BUFFER));
        self.add_accessor(json!({
            "bufferView": view,
            "componentType": component,
            "count": indices.len(),
            "type": "SCALAR",
        }))
    }
}

/// Calls `f` on every accessor reference the document holds where glTF and the
/// extensions tbn knows put them: primitive attributes, indices and morph targets, skins'
/// inverse bind matrices, animation samplers, and `EXT_mesh_gpu_instancing` attributes.
pub(crate) fn accessor_refs(root: &mut Map<String, Value>, f: &mut dyn FnMut(&mut Value)) {
    let each_value = |map: Option<&mut Value>, f: &mut dyn FnMut(&mut Value)| {
        if let Some(Value::Object(m)) = map {
            m.values_mut().for_each(&mut *f);
        }
    };
    for p in primitives(root) {
        each_value(p.get_mut("attributes"), f);
        if let Some(i) = p.get_mut("indices") {
            f(i);
        }
        for t in p
            .get_mut("targets")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            each_value(Some(t), f);
        }
    }
    for skin in list(root, "skins") {
        if let Some(i) = skin.get_mut("inverseBindMatrices") {
            f(i);
        }
    }
    for animation in list(root, "animations") {
        for s in animation
            .get_mut("samplers")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            for key in ["input", "output"] {
                if let Some(i) = s.get_mut(key) {
                    f(i);
                }
            }
        }
    }
    for node in list(root, "nodes") {
        let instancing = node
            .get_mut("extensions")
            .and_then(|e| e.get_mut("EXT_mesh_gpu_instancing"))
            .and_then(|e| e.get_mut("attributes"));
        each_value(instancing, f);
    }
}

/// Calls `f` on every buffer view reference: accessors (and their sparse indices and
/// values), images, and Draco-compressed primitives.
pub(crate) fn view_refs(root: &mut Map<String, Value>, f: &mut dyn FnMut(&mut Value)) {
    for a in list(root, "accessors") {
        if let Some(v) = a.get_mut("bufferView") {
            f(v);
        }
        if let Some(sparse) = a.get_mut("sparse") {
            for key in ["indices", "values"] {
                if let Some(v) = sparse.get_mut(key).and_then(|s| s.get_mut("bufferView")) {
                    f(v);
                }
            }
        }
    }
    for image in list(root, "images") {
        if let Some(v) = image.get_mut("bufferView") {
            f(v);
        }
    }
    for p in primitives(root) {
        let draco = p
            .get_mut("extensions")
            .and_then(|e| e.get_mut("KHR_draco_mesh_compression"))
            .and_then(|d| d.get_mut("bufferView"));
        if let Some(v) = draco {
            f(v);
        }
    }
}

/// Every primitive of every mesh.
fn primitives(root: &mut Map<String, Value>) -> impl Iterator<Item = &mut Value> {
    list(root, "meshes").flat_map(|mesh| {
        mesh.get_mut("primitives")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
    })
}

/// The elements of top-level array `key` (none when absent).
fn list<'a>(root: &'a mut Map<String, Value>, key: &str) -> impl Iterator<Item = &'a mut Value> {
    root.get_mut(key)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
}

/// Extensions whose JSON refers to no accessor or buffer view, or only where
/// [`accessor_refs`] and [`view_refs`] look.
const KNOWN_EXTENSIONS: [&str; 12] = [
    "KHR_texture_transform",
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "EXT_texture_webp",
    "KHR_texture_basisu",
    "KHR_lights_punctual",
    "KHR_materials_variants",
    "KHR_draco_mesh_compression",
    "EXT_mesh_gpu_instancing",
    "KHR_animation_pointer",
    "KHR_xmp_json_ld",
];

/// Whether every extension the document uses is one whose references tbn knows
/// (`KHR_materials_*` refer to textures only).
pub(crate) fn every_extension_known(root: &Map<String, Value>) -> bool {
    root.get("extensionsUsed")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(Value::as_str)
        .all(|e| e.starts_with("KHR_materials_") || KNOWN_EXTENSIONS.contains(&e))
}

/// How many references each element of `key` has, by `refs`.
pub(crate) fn counts(root: &mut Map<String, Value>, key: &str, refs: Refs) -> Vec<usize> {
    let n = root.get(key).and_then(Value::as_array).map_or(0, Vec::len);
    let mut counts = vec![0usize; n];
    refs(root, &mut |v| {
        if let Some(i) = v.as_u64().and_then(|i| usize::try_from(i).ok())
            && let Some(c) = counts.get_mut(i)
        {
            *c += 1;
        }
    });
    counts
}

/// Removes the elements of `key` that had references (`before`) and now have none, and
/// renumbers every reference (`refs`) to the elements after them. Returns how many went.
pub(crate) fn remove_orphans(
    root: &mut Map<String, Value>,
    key: &str,
    before: &[usize],
    refs: Refs,
) -> usize {
    let after = counts(root, key, refs);
    let orphan: Vec<bool> = after
        .iter()
        .enumerate()
        .map(|(i, &a)| a == 0 && before.get(i).is_some_and(|&b| b > 0))
        .collect();
    let removed = orphan.iter().filter(|&&o| o).count();
    if removed == 0 {
        return 0;
    }
    // New index of each kept element.
    let mut new_index = Vec::with_capacity(orphan.len());
    let mut next = 0u64;
    for &o in &orphan {
        new_index.push(next);
        next += u64::from(!o);
    }
    refs(root, &mut |v| {
        if let Some(i) = v.as_u64().and_then(|i| usize::try_from(i).ok())
            && let Some(&n) = new_index.get(i)
        {
            *v = n.into();
        }
    });
    if let Some(Value::Array(items)) = root.get_mut(key) {
        let mut k = 0;
        items.retain(|_| {
            let keep = !orphan.get(k).copied().unwrap_or(false);
            k += 1;
            keep
        });
    }
    removed
}

/// Drops the bytes of the main buffer that no buffer view (or meshopt-compressed view)
/// refers to, moving the referenced ranges together (each kept at a 4-byte boundary) and
/// rewriting their offsets. Returns how many bytes went.
pub(crate) fn compact(ed: &mut Editor) -> usize {
    let main = ed.main as u64;
    // (view index, which offset field, offset, length) for every range in the main buffer.
    let mut ranges: Vec<(usize, bool, usize, usize)> = Vec::new();
    let views = ed
        .root
        .get("bufferViews")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    for (i, v) in views.iter().enumerate() {
        let range = |o: &Value| -> Option<(usize, usize)> {
            Some((
                o.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize,
                o.get("byteLength")?.as_u64()? as usize,
            ))
        };
        if v.get("buffer").and_then(Value::as_u64) == Some(main)
            && let Some((o, l)) = range(v)
        {
            ranges.push((i, false, o, l));
        }
        for ext in ["EXT_meshopt_compression", "KHR_meshopt_compression"] {
            if let Some(e) = v.get("extensions").and_then(|x| x.get(ext))
                && e.get("buffer").and_then(Value::as_u64) == Some(main)
                && let Some((o, l)) = range(e)
            {
                ranges.push((i, true, o, l));
            }
        }
    }
    ranges.sort_by_key(|r| r.2);
    let old = std::mem::take(&mut ed.main_bytes);
    let mut moved: Vec<(usize, bool, usize)> = Vec::new();
    // Overlapping ranges (views sharing bytes) move together.
    let mut current: Option<(usize, usize, usize)> = None; // (old start, old end, new start)
    for &(i, ext, o, l) in &ranges {
        let end = (o + l).min(old.len());
        match current {
            Some((s, e, n)) if o < e => {
                if end > e {
                    ed.main_bytes.extend_from_slice(&old[e..end]);
                    current = Some((s, end, n));
                }
                moved.push((i, ext, n + (o - s)));
            }
            _ => {
                while !ed.main_bytes.len().is_multiple_of(4) {
                    ed.main_bytes.push(0);
                }
                let n = ed.main_bytes.len();
                ed.main_bytes.extend_from_slice(&old[o.min(end)..end]);
                current = Some((o, end, n));
                moved.push((i, ext, n));
            }
        }
    }
    if let Some(Value::Array(views)) = ed.root.get_mut("bufferViews") {
        for (i, ext, offset) in moved {
            let Some(v) = views.get_mut(i) else { continue };
            if ext {
                for name in ["EXT_meshopt_compression", "KHR_meshopt_compression"] {
                    if let Some(e) = v.get_mut("extensions").and_then(|x| x.get_mut(name))
                        && e.get("buffer").and_then(Value::as_u64) == Some(main)
                    {
                        e["byteOffset"] = offset.into();
                    }
                }
            } else {
                v["byteOffset"] = offset.into();
            }
        }
    }
    old.len().saturating_sub(ed.main_bytes.len())
}
