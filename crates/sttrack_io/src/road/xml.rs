//! What the XML readers (LandXML, OpenDRIVE) share: the file name for messages and typed
//! attribute parsing with errors naming the XML path.

use super::RoadError;
use roxmltree::Node;

/// The file being read, for messages.
pub(crate) struct Ctx<'a> {
    /// File name as shown in messages.
    pub(crate) file: &'a str,
}

impl Ctx<'_> {
    /// An error at XML path `path`.
    pub(crate) fn err(&self, path: &str, message: String) -> RoadError {
        RoadError::Xml {
            file: self.file.to_string(),
            path: path.to_string(),
            message,
        }
    }

    /// The finite number in attribute `attr` of `n`.
    pub(crate) fn num(&self, n: Node, path: &str, attr: &str) -> Result<f64, RoadError> {
        let v = n
            .attribute(attr)
            .ok_or_else(|| self.err(path, format!("missing attribute `{attr}`")))?;
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                self.err(
                    path,
                    format!("attribute `{attr}`: expected a number, got {v:?}"),
                )
            })
    }
}
