//! The one error type of the crate.
//!
//! Every message names the file (or the built-in mesh, or the scene entry) and what is wrong
//! with it, e.g. `teapot.obj: the mesh has no faces` or
//! `scene.toml: unknown field 'colour' in [object.material], expected one of ...`.

use std::path::{Path, PathBuf};

/// Anything that can go wrong while building, loading or checking a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },

    /// A mesh without a single triangle.
    #[error("{name}: the mesh has no faces")]
    NoFaces {
        /// The mesh's file or built-in name.
        name: String,
    },

    /// A triangle refers to a vertex that does not exist.
    #[error(
        "{name}: triangle {triangle} refers to vertex {index}, but the mesh has {vertices} vertices"
    )]
    IndexOutOfRange {
        /// The mesh's file or built-in name.
        name: String,
        /// The triangle's number, from 0.
        triangle: usize,
        /// The offending vertex index.
        index: u32,
        /// How many vertices the mesh has.
        vertices: usize,
    },

    /// A vertex attribute holds NaN or an infinity.
    #[error("{name}: vertex {vertex} has a non-finite {attribute} {value}")]
    NonFinite {
        /// The mesh's file or built-in name.
        name: String,
        /// The vertex's number, from 0.
        vertex: usize,
        /// `position`, `normal` or `uv`.
        attribute: &'static str,
        /// The value, as text.
        value: String,
    },

    /// A per-vertex attribute array whose length does not match the positions.
    #[error("{name}: the mesh has {got} {attribute}s for {expected} vertices")]
    AttributeLength {
        /// The mesh's file or built-in name.
        name: String,
        /// `normal` or `uv`.
        attribute: &'static str,
        /// The attribute array's length.
        got: usize,
        /// The number of positions.
        expected: usize,
    },

    /// A mesh, model or scene file whose contents are wrong (bad syntax, broken references,
    /// unknown keys, unsupported features).
    #[error("{}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, in words.
        message: String,
    },

    /// A texture that could not be loaded.
    #[error("texture {}: {message}", path.display())]
    Texture {
        /// The texture file (or `model.glb#image3` for an image inside a model).
        path: PathBuf,
        /// What is wrong, in words.
        message: String,
    },

    /// An image file that could not be read or decoded (the message names the file).
    #[error(transparent)]
    Image(#[from] mirrorball_io::IoError),

    /// A built-in mesh name that is not known, or whose parameter is out of range.
    #[error("built-in mesh '{name}': {message}")]
    Builtin {
        /// The name as given.
        name: String,
        /// What is wrong, in words.
        message: String,
    },

    /// A scene whose objects have no triangles at all.
    #[error("{name}: the scene has no faces to draw")]
    EmptyScene {
        /// The scene file, mesh file or built-in name.
        name: String,
    },

    /// The environment map could not be read (the message names the file).
    #[error("loading the environment {spec}: {source}")]
    Environment {
        /// The environment as named: a file, a `{face}` pattern.
        spec: String,
        /// What went wrong.
        #[source]
        source: mirrorball_io::IoError,
    },

    /// The environment's lighting for rough surfaces could not be baked (a size over a limit).
    #[error("baking the lighting of the environment {spec}: {source}")]
    Lighting {
        /// The environment as named.
        spec: String,
        /// What went wrong.
        #[source]
        source: mirrorball_core::SizeError,
    },

    /// A value in a scene that makes no sense (a camera whose eye is its target, a zero scale).
    #[error("{context}: {message}")]
    Invalid {
        /// Where: the scene file and the entry.
        context: String,
        /// What is wrong, in words.
        message: String,
    },

    /// A vertex position so far out that products of coordinates would overflow.
    #[error(
        "{name}: vertex {vertex} has position {value}, beyond the limit of {} in a coordinate",
        crate::MAX_COORDINATE
    )]
    FarPosition {
        /// The mesh's file or built-in name.
        name: String,
        /// The vertex's number, from 0.
        vertex: usize,
        /// The position, as text.
        value: String,
    },

    /// A model or scene that would make more triangles than the limit allows (counted before
    /// anything is built, every instance of a shared mesh counted).
    #[error("{name}: the scene would have {triangles} triangles, more than the limit of {limit}")]
    TooManyTriangles {
        /// The scene file, model file or built-in mesh.
        name: String,
        /// How many triangles it asks for.
        triangles: u64,
        /// The limit.
        limit: u64,
    },

    /// A model or scene whose meshes would take the process over its memory budget.
    #[error("{name}: {source}")]
    Memory {
        /// The scene file, model file or built-in mesh.
        name: String,
        /// The request and the budget.
        source: mirrorball_core::MemoryError,
    },

    /// A file a model refers to (a glTF buffer or image, an OBJ material library or texture)
    /// that lies outside the model's folder, which a load does not read unless told to.
    #[error(
        "{}: {what} {} is outside the model's folder {}",
        path.display(),
        reference.display(),
        folder.display()
    )]
    OutsideFolder {
        /// The file that holds the reference.
        path: PathBuf,
        /// What is referred to: `buffer 0`, `image 2`, `material library`, `texture`.
        what: String,
        /// The file referred to, as the model names it (joined to the model's folder).
        reference: PathBuf,
        /// The model's folder, with symbolic links resolved.
        folder: PathBuf,
    },

    /// An error in something a scene file names (a built-in mesh, a model, a texture, the
    /// environment), with where the scene file names it.
    #[error("{context}: {source}")]
    InScene {
        /// The scene file, the line and the entry: `scene.toml: line 7: [[object]] 2`.
        context: String,
        /// What went wrong.
        #[source]
        source: Box<SceneError>,
    },
}

impl SceneError {
    /// A [`SceneError::Format`] for `path`.
    pub(crate) fn format(path: &Path, message: impl Into<String>) -> Self {
        SceneError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    /// The error wrapped with where a scene file names what failed.
    pub(crate) fn in_scene(self, context: impl Into<String>) -> Self {
        SceneError::InScene {
            context: context.into(),
            source: Box::new(self),
        }
    }

    /// A [`SceneError::Io`] for `path`.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        SceneError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
