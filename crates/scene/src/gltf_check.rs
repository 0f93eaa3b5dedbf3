//! Checks of a glTF document before anything in it is followed: every index in range, every
//! buffer view inside its buffer and every accessor inside its view, the component types
//! allowed for each use, and a node hierarchy that is a tree. The `gltf` crate indexes and
//! unwraps what it is given; after these checks its calls have nothing left to fail on.
//!
//! What each primitive drawn as triangles must hold (glTF 2.0, section 3.7.2):
//! `POSITION` and `NORMAL` are `VEC3` of floats, `TEXCOORD_0` a `VEC2` of floats or of
//! normalised unsigned bytes or shorts, the indices `SCALAR` unsigned bytes, shorts or ints;
//! none sparse, each in a buffer view.

use glam::Mat4;
use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;
use gltf::mesh::Mode;

/// Checks the document's references and data layout; the message says what is wrong.
pub(crate) fn check_document(root: &json::Root) -> Result<(), String> {
    check_views(root)?;
    check_accessors(root)?;
    check_meshes(root)?;
    check_materials(root)?;
    check_nodes(root)
}

/// `what` names entry `index` of a list `len` long.
fn in_range(
    what: impl FnOnce() -> String,
    index: usize,
    len: usize,
    list: &str,
) -> Result<(), String> {
    if index < len {
        Ok(())
    } else {
        Err(format!(
            "{} names {list} {index}, but the file has {len} {list}s",
            what()
        ))
    }
}

fn check_views(root: &json::Root) -> Result<(), String> {
    for (i, v) in root.buffer_views.iter().enumerate() {
        let b = v.buffer.value();
        in_range(
            || format!("buffer view {i}"),
            b,
            root.buffers.len(),
            "buffer",
        )?;
        let offset = v.byte_offset.map_or(0, |o| o.0);
        let end = offset.checked_add(v.byte_length.0);
        let buffer_len = root.buffers[b].byte_length.0;
        if end.is_none_or(|e| e > buffer_len) {
            return Err(format!(
                "buffer view {i} runs past the end of buffer {b} ({buffer_len} bytes)"
            ));
        }
        if let Some(s) = v.byte_stride {
            if s.0 != 0 && !(4..=252).contains(&s.0) {
                return Err(format!(
                    "buffer view {i} has a stride of {} bytes (glTF allows 4 to 252)",
                    s.0
                ));
            }
        }
    }
    Ok(())
}

/// Bytes of one component.
fn component_size(c: ComponentType) -> u64 {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn check_accessors(root: &json::Root) -> Result<(), String> {
    let views = root.buffer_views.len();
    for (i, a) in root.accessors.iter().enumerate() {
        if let Some(s) = &a.sparse {
            in_range(
                || format!("accessor {i}'s sparse indices"),
                s.indices.buffer_view.value(),
                views,
                "buffer view",
            )?;
            in_range(
                || format!("accessor {i}'s sparse values"),
                s.values.buffer_view.value(),
                views,
                "buffer view",
            )?;
        }
        let Some(view) = a.buffer_view else { continue };
        in_range(
            || format!("accessor {i}"),
            view.value(),
            views,
            "buffer view",
        )?;
        let (Checked::Valid(c), Checked::Valid(t)) = (&a.component_type, &a.type_) else {
            // told by the gltf crate's own validation
            continue;
        };
        let count = a.count.0;
        if count == 0 {
            return Err(format!("accessor {i} is empty (count 0)"));
        }
        let v = &root.buffer_views[view.value()];
        let element = component_size(c.0) * t.multiplicity() as u64;
        let stride = v.byte_stride.map_or(0, |s| s.0 as u64);
        let stride = if stride == 0 { element } else { stride };
        if stride < element {
            return Err(format!(
                "accessor {i}: its {element}-byte elements overlap in buffer view {} (stride \
                 {stride})",
                view.value()
            ));
        }
        let end = stride
            .checked_mul(count - 1)
            .and_then(|s| s.checked_add(a.byte_offset.map_or(0, |o| o.0)))
            .and_then(|s| s.checked_add(element));
        if end.is_none_or(|e| e > v.byte_length.0) {
            return Err(format!(
                "accessor {i}: {count} elements run past the end of buffer view {}",
                view.value()
            ));
        }
    }
    Ok(())
}

/// Whether a primitive is drawn (as triangles); others are skipped.
pub(crate) fn is_drawn(p: &json::mesh::Primitive) -> bool {
    matches!(
        p.mode,
        Checked::Valid(Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)
    )
}

/// `mesh 'Name' primitive 0` or `mesh 3 primitive 0`, as parts are named.
pub(crate) fn primitive_name(root: &json::Root, mesh: usize, prim: usize) -> String {
    match root.meshes[mesh].name.as_deref() {
        Some(n) => format!("mesh '{n}' primitive {prim}"),
        None => format!("mesh {mesh} primitive {prim}"),
    }
}

fn check_meshes(root: &json::Root) -> Result<(), String> {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let name = || primitive_name(root, m, p);
            for (semantic, acc) in &prim.attributes {
                let sem = match semantic {
                    Checked::Valid(s) => s.to_string(),
                    Checked::Invalid => "an attribute".into(),
                };
                in_range(
                    || format!("{}: {sem}", name()),
                    acc.value(),
                    accessors,
                    "accessor",
                )?;
            }
            if let Some(acc) = prim.indices {
                in_range(
                    || format!("{}: the indices", name()),
                    acc.value(),
                    accessors,
                    "accessor",
                )?;
            }
            if let Some(mat) = prim.material {
                in_range(name, mat.value(), root.materials.len(), "material")?;
            }
            for target in prim.targets.iter().flatten() {
                for acc in [target.positions, target.normals, target.tangents]
                    .into_iter()
                    .flatten()
                {
                    in_range(
                        || format!("{}: a morph target", name()),
                        acc.value(),
                        accessors,
                        "accessor",
                    )?;
                }
            }
            if is_drawn(prim) {
                check_drawn(root, prim).map_err(|e| format!("{}: {e}", name()))?;
            }
        }
    }
    Ok(())
}

/// The types a drawn primitive's attributes and indices must have (see the module docs).
fn check_drawn(root: &json::Root, prim: &json::mesh::Primitive) -> Result<(), String> {
    use json::mesh::Semantic;
    let attribute = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
    let float = [ComponentType::F32];
    let Some(position) = attribute(Semantic::Positions) else {
        return Err("it has no POSITION".into());
    };
    check_use(root, position, "POSITION", Type::Vec3, &float)?;
    if let Some(n) = attribute(Semantic::Normals) {
        check_use(root, n, "NORMAL", Type::Vec3, &float)?;
    }
    if let Some(uv) = attribute(Semantic::TexCoords(0)) {
        let allowed = [ComponentType::F32, ComponentType::U8, ComponentType::U16];
        check_use(root, uv, "TEXCOORD_0", Type::Vec2, &allowed)?;
    }
    if let Some(i) = prim.indices {
        let allowed = [ComponentType::U8, ComponentType::U16, ComponentType::U32];
        check_use(root, i.value(), "the indices", Type::Scalar, &allowed)?;
    }
    Ok(())
}

fn type_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "signed bytes",
        ComponentType::U8 => "unsigned bytes",
        ComponentType::I16 => "signed shorts",
        ComponentType::U16 => "unsigned shorts",
        ComponentType::U32 => "unsigned ints",
        ComponentType::F32 => "floats",
    }
}

/// Accessor `index`, used as `what`, must hold `t`s of one of `allowed`, in a buffer view.
fn check_use(
    root: &json::Root,
    index: usize,
    what: &str,
    t: Type,
    allowed: &[ComponentType],
) -> Result<(), String> {
    let a = &root.accessors[index];
    let fail = |m: String| Err(format!("{what} (accessor {index}) {m}"));
    if a.sparse.is_some() {
        return fail("is sparse, which is not supported".into());
    }
    if a.buffer_view.is_none() {
        return fail("has no buffer view".into());
    }
    let want = || {
        let names: Vec<&str> = allowed.iter().map(|&c| type_name(c)).collect();
        format!("{} of {}", kind_name(t), names.join(" or "))
    };
    match (&a.component_type, &a.type_) {
        (Checked::Valid(c), Checked::Valid(got)) if *got == t && allowed.contains(&c.0) => Ok(()),
        (Checked::Valid(c), Checked::Valid(got)) => fail(format!(
            "holds {} of {}, but must hold {}",
            kind_name(*got),
            type_name(c.0),
            want()
        )),
        _ => fail(format!("has an unknown type, but must hold {}", want())),
    }
}

/// The accessor type as glTF spells it.
fn kind_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn check_materials(root: &json::Root) -> Result<(), String> {
    for (m, mat) in root.materials.iter().enumerate() {
        if let Some(info) = &mat.pbr_metallic_roughness.base_color_texture {
            in_range(
                || format!("material {m}'s base colour"),
                info.index.value(),
                root.textures.len(),
                "texture",
            )?;
        }
    }
    for (t, tex) in root.textures.iter().enumerate() {
        in_range(
            || format!("texture {t}"),
            tex.source.value(),
            root.images.len(),
            "image",
        )?;
    }
    for (i, img) in root.images.iter().enumerate() {
        match (&img.buffer_view, &img.uri) {
            (Some(v), _) => in_range(
                || format!("image {i}"),
                v.value(),
                root.buffer_views.len(),
                "buffer view",
            )?,
            (None, Some(_)) => {}
            (None, None) => return Err(format!("image {i} has neither a uri nor a buffer view")),
        }
    }
    Ok(())
}

fn check_nodes(root: &json::Root) -> Result<(), String> {
    let nodes = root.nodes.len();
    for (i, n) in root.nodes.iter().enumerate() {
        for c in n.children.iter().flatten() {
            in_range(|| format!("node {i}'s children"), c.value(), nodes, "node")?;
        }
        if let Some(m) = n.mesh {
            in_range(|| format!("node {i}"), m.value(), root.meshes.len(), "mesh")?;
        }
        if let Some(c) = n.camera {
            in_range(
                || format!("node {i}"),
                c.value(),
                root.cameras.len(),
                "camera",
            )?;
        }
    }
    for (s, scene) in root.scenes.iter().enumerate() {
        for n in &scene.nodes {
            in_range(|| format!("scene {s}"), n.value(), nodes, "node")?;
        }
    }
    if let Some(s) = root.scene {
        in_range(
            || "the default scene".into(),
            s.value(),
            root.scenes.len(),
            "scene",
        )?;
    }
    Ok(())
}

/// The root nodes drawn: the default scene's (or the first scene's) or, in a file without
/// scenes, every node that is nobody's child.
fn roots(root: &json::Root) -> Vec<usize> {
    let scene = root
        .scene
        .map(|s| s.value())
        .or((!root.scenes.is_empty()).then_some(0));
    match scene {
        Some(s) => root.scenes[s].nodes.iter().map(|n| n.value()).collect(),
        None => {
            let mut is_child = vec![false; root.nodes.len()];
            for n in &root.nodes {
                for c in n.children.iter().flatten() {
                    is_child[c.value()] = true;
                }
            }
            (0..root.nodes.len()).filter(|&n| !is_child[n]).collect()
        }
    }
}

/// Every node drawn, depth first (a node, then its children in order), with its transform
/// composed with its parents' (`model_from_node = parent * local`). A node reached twice (a
/// node with two parents, listed twice, or its own ancestor) is an error: the hierarchy
/// must be a tree.
pub(crate) fn walk(doc: &gltf::Document) -> Result<Vec<(usize, Mat4)>, String> {
    let root = doc.as_json();
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let mut seen = vec![false; nodes.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, Mat4)> = roots(root)
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    while let Some((n, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[n], true) {
            return Err(format!(
                "node {n} is reached twice in the node hierarchy (a node may have one parent \
                 only and may not be its own ancestor)"
            ));
        }
        let transform = parent * Mat4::from_cols_array_2d(&nodes[n].transform().matrix());
        out.push((n, transform));
        let children = root.nodes[n].children.iter().flatten();
        stack.extend(children.rev().map(|c| (c.value(), transform)));
    }
    Ok(out)
}

/// The triangles primitive `prim` makes (from its accessors' counts; 0 when not drawn).
pub(crate) fn primitive_triangles(root: &json::Root, prim: &json::mesh::Primitive) -> u64 {
    let Checked::Valid(mode) = prim.mode else {
        return 0;
    };
    let position = prim
        .attributes
        .get(&Checked::Valid(json::mesh::Semantic::Positions));
    let n = match prim.indices.or(position.copied()) {
        Some(a) => root.accessors[a.value()].count.0,
        None => 0,
    };
    match mode {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    }
}
