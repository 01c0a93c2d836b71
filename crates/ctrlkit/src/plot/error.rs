//! Why a figure could not be rendered: a figure that cannot be drawn as given (the caller's
//! input), or a failure of the font, the drawing backend or the PNG encoder.

use std::path::PathBuf;

/// Everything rendering a [`Figure`](super::Figure) can refuse or fail at.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A figure without panels.
    #[error("figure {title:?} has no panels")]
    NoPanels {
        /// The figure's title.
        title: String,
    },
    /// A figure whose grid has zero columns.
    #[error("figure {title:?}: columns must be at least 1")]
    NoColumns {
        /// The figure's title.
        title: String,
    },
    /// Panels smaller than 200 × 150 px leave no room for the axes.
    #[error("panel size {width}x{height} px is too small (minimum 200x150)")]
    PanelTooSmall {
        /// Requested panel width, px.
        width: u32,
        /// Requested panel height, px.
        height: u32,
    },
    /// A figure wider or taller than 16 384 px, or of more than 64 million pixels.
    #[error("figure of {width}x{height} px is too large")]
    FigureTooLarge {
        /// Width of the whole figure, px.
        width: u64,
        /// Height of the whole figure, px.
        height: u64,
    },
    /// A series whose abscissae and ordinates differ in number.
    #[error("series {label:?} has {x} x values but {y} y values")]
    SeriesLength {
        /// The series' label.
        label: String,
        /// Number of abscissae.
        x: usize,
        /// Number of ordinates.
        y: usize,
    },
    /// An explicit axis range that is not finite or not increasing.
    #[error("{axis} range ({lo}, {hi}) must be finite with min < max")]
    InvalidRange {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Requested minimum.
        lo: f64,
        /// Requested maximum.
        hi: f64,
    },
    /// An explicit range of a logarithmic axis that reaches zero or below.
    #[error("{axis} range ({lo}, {hi}) must be positive on a logarithmic axis")]
    NonPositiveLogRange {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Requested minimum.
        lo: f64,
        /// Requested maximum.
        hi: f64,
    },
    /// Data whose extent overflows f64 (e.g. from −1e308 to 1e308).
    #[error("data range ({lo}, {hi}) is too large to plot")]
    DataRangeTooLarge {
        /// Smallest finite value.
        lo: f64,
        /// Largest finite value.
        hi: f64,
    },
    /// A file name whose extension names no image format this module writes.
    #[error("cannot tell the image format of {}: use .svg or .png", .path.display())]
    UnknownFormat {
        /// The file name.
        path: PathBuf,
    },
    /// An option of a ready-made figure ([`bode`](super::bode), [`step`](super::step)) out
    /// of its range.
    #[error("option `{name}` = {value}: {accepted}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// The offending value.
        value: String,
        /// The accepted range.
        accepted: &'static str,
    },
    /// The response of a ready-made figure could not be computed; the cause (refused input
    /// or a numerical failure) is the [`source`](std::error::Error::source).
    #[error("computing the plotted response")]
    Core(#[source] crate::Error),
    /// One panel failed; the cause is the [`source`](std::error::Error::source).
    #[error("panel {index} ({title:?})")]
    Panel {
        /// 1-based position of the panel in the figure.
        index: usize,
        /// The panel's title.
        title: String,
        /// Why the panel failed.
        #[source]
        source: Box<Error>,
    },
    /// The embedded font could not be loaded or parsed.
    #[error("the embedded DejaVu Sans font could not be {0}")]
    Font(&'static str),
    /// Text could not be measured with the embedded font.
    #[error("measuring {what}: {message}")]
    Measure {
        /// What was measured.
        what: String,
        /// The font library's message.
        message: String,
    },
    /// The drawing backend or the PNG encoder failed.
    #[error("{what}")]
    Backend {
        /// The step that failed (e.g. `"drawing axes"`).
        what: &'static str,
        /// The backend's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl Error {
    /// `true` when the figure cannot be drawn as given (the caller's input), `false` when
    /// the font, the backend or the encoder failed on a drawable figure.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::Panel { source, .. } => source.is_bad_input(),
            Error::Core(e) => e.is_bad_input(),
            Error::Font(_) | Error::Measure { .. } | Error::Backend { .. } => false,
            _ => true,
        }
    }
}

/// Result alias of the plot module.
pub type Result<T> = std::result::Result<T, Error>;

/// Names the failed step of a backend call, like `anyhow::Context` (the core has no anyhow).
pub(super) trait Context<T> {
    /// Wraps the error as [`Error::Backend`] with `what` as its message.
    fn context(self, what: &'static str) -> Result<T>;
}

impl<T, E> Context<T> for std::result::Result<T, E>
where
    E: std::error::Error + Send + Sync + 'static,
{
    fn context(self, what: &'static str) -> Result<T> {
        self.map_err(|e| Error::Backend {
            what,
            source: Box::new(e),
        })
    }
}
