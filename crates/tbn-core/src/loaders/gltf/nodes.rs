//! The node tree: each mesh's placements in the default scene.

use glam::Mat4;
use gltf::Document;

use crate::mesh::Instance;

/// Walks the default scene (else scene 0, else every root node) with an explicit stack,
/// visiting each node at most once, so a cyclic or shared hierarchy cannot hang or
/// recurse without bound.
pub(super) fn load_instances(document: &Document) -> Result<Vec<Instance>, String> {
    let nodes: Vec<gltf::Node<'_>> = document.nodes().collect();
    let roots: Vec<usize> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().map(|n| n.index()).collect(),
        None => {
            let mut is_child = vec![false; nodes.len()];
            for node in &nodes {
                for child in node.children() {
                    if let Some(flag) = is_child.get_mut(child.index()) {
                        *flag = true;
                    }
                }
            }
            (0..nodes.len())
                .filter(|&i| is_child.get(i) == Some(&false))
                .collect()
        }
    };
    let mut visited = vec![false; nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|i| (i, Mat4::IDENTITY))
        .collect();
    let mut instances = Vec::new();
    while let Some((i, parent)) = stack.pop() {
        let (Some(node), Some(seen)) = (nodes.get(i), visited.get_mut(i)) else {
            continue;
        };
        if *seen {
            continue;
        }
        *seen = true;
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(format!("node {i}: its transform is not finite"));
        }
        if let Some(mesh) = node.mesh() {
            instances.push(Instance {
                mesh: mesh.index(),
                transform: world,
            });
        }
        let children: Vec<usize> = node.children().map(|c| c.index()).collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    Ok(instances)
}
