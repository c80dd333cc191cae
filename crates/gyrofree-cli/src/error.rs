//! The command line's error: every library error, each of which names its file. All are the
//! user's input (exit 2).

/// An error a command reports on one line of stderr (exit 2).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file that cannot be read, parsed or written.
    #[error(transparent)]
    File(#[from] gyrofree_io::Error),
    /// A point or mesh file.
    #[error(transparent)]
    Mesh(#[from] gyrofree_mesh::MeshError),
    /// A record or array the pipeline rejects.
    #[error(transparent)]
    Pipeline(#[from] gyrofree::Error),
    /// Arguments that parse but do not fit together.
    #[error("{0}")]
    Usage(String),
}
