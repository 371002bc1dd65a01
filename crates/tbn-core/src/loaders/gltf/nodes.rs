//! The node tree: each mesh's placements in the default scene.

use glam::{Mat4, Quat, Vec3};

use super::Doc;
use super::json::{Obj, element, top};
use crate::error::LoadError;
use crate::mesh::Instance;

/// A node's local transform: `matrix` (column-major), or translation · rotation · scale.
fn local_transform(node: &Obj<'_>) -> Result<Mat4, String> {
    if let Some(m) = node.floats::<16>("matrix")? {
        return Ok(Mat4::from_cols_array(&m));
    }
    let t = node.floats::<3>("translation")?.unwrap_or([0.0; 3]);
    let r = node
        .floats::<4>("rotation")?
        .unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let s = node.floats::<3>("scale")?.unwrap_or([1.0; 3]);
    // glTF rotations are unit quaternions (x, y, z, w); renormalised against rounding.
    let q = Quat::from_array(r);
    let q = if q.length_squared() > 0.0 {
        q.normalize()
    } else {
        Quat::IDENTITY
    };
    Ok(Mat4::from_scale_rotation_translation(
        Vec3::from(s),
        q,
        Vec3::from(t),
    ))
}

/// The root nodes: the default scene's (else scene 0's), else every node that is nobody's
/// child.
fn roots(doc: &Doc<'_>, nodes: usize) -> Result<Vec<usize>, String> {
    let scenes = top(doc.root, "scenes")?;
    let scene = match doc.root.get("scene").and_then(serde_json::Value::as_u64) {
        Some(s) => Some(s as usize),
        None => (!scenes.is_empty()).then_some(0),
    };
    if let Some(s) = scene {
        let what = format!("scene {s}");
        let scene = element(doc.root, "scenes", s, &what)?;
        return scene
            .list("nodes")?
            .iter()
            .map(|n| {
                n.as_u64()
                    .map(|n| n as usize)
                    .ok_or_else(|| format!("{what}: nodes holds {n}, not a node index"))
            })
            .collect();
    }
    let mut is_child = vec![false; nodes];
    for (i, node) in top(doc.root, "nodes")?.iter().enumerate() {
        let what = format!("node {i}");
        for c in Obj::new(&what, node)?.list("children")? {
            if let Some(flag) = c.as_u64().and_then(|c| is_child.get_mut(c as usize)) {
                *flag = true;
            }
        }
    }
    Ok((0..nodes).filter(|&i| !is_child[i]).collect())
}

/// Walks the default scene with an explicit stack, visiting each node at most once, so a
/// cyclic or shared hierarchy cannot hang or recurse without bound.
pub(super) fn load_instances(doc: &Doc<'_>) -> Result<Vec<Instance>, LoadError> {
    let nodes = top(doc.root, "nodes").map_err(|m| doc.malformed(m))?;
    let meshes = top(doc.root, "meshes").map_err(|m| doc.malformed(m))?.len();
    let roots = roots(doc, nodes.len()).map_err(|m| doc.malformed(m))?;
    let mut visited = vec![false; nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|i| (i, Mat4::IDENTITY))
        .collect();
    let mut instances = Vec::new();
    while let Some((i, parent)) = stack.pop() {
        let (Some(value), Some(seen)) = (nodes.get(i), visited.get_mut(i)) else {
            return Err(doc.malformed(format!(
                "node {i} does not exist: there are {} nodes",
                nodes.len()
            )));
        };
        if *seen {
            continue;
        }
        *seen = true;
        let what = format!("node {i}");
        let node = Obj::new(&what, value).map_err(|m| doc.malformed(m))?;
        let world = parent * local_transform(&node).map_err(|m| doc.malformed(m))?;
        if !world.is_finite() {
            return Err(doc.malformed(format!("{what}: its transform is not finite")));
        }
        if let Some(mesh) = node.index("mesh").map_err(|m| doc.malformed(m))? {
            if mesh >= meshes {
                return Err(doc.malformed(format!(
                    "{what}: mesh {mesh} does not exist: there are {meshes} meshes"
                )));
            }
            if node.extension("EXT_mesh_gpu_instancing").is_some() {
                doc.skip(
                    format!("{what} EXT_mesh_gpu_instancing"),
                    "instances not expanded: the mesh is shown once",
                );
            }
            instances.push(Instance {
                mesh,
                transform: world,
            });
        }
        let children = node.list("children").map_err(|m| doc.malformed(m))?;
        for c in children.iter().rev() {
            let c = c.as_u64().ok_or_else(|| {
                doc.malformed(format!("{what}: children holds {c}, not a node index"))
            })?;
            stack.push((c as usize, world));
        }
    }
    Ok(instances)
}
