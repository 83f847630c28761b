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

/// Whether the root element of the XML text `text` is `<name …>`. Cheap: skips the BOM, the
/// declaration, comments and the doctype and looks only at the first element tag (the
/// document is not parsed, so a malformed one is found out by its reader).
pub(crate) fn root_is(text: &str, name: &str) -> bool {
    let mut rest = text.trim_start_matches('\u{feff}');
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("<?") {
            rest = r.split_once("?>").map_or("", |(_, b)| b);
        } else if let Some(r) = rest.strip_prefix("<!--") {
            rest = r.split_once("-->").map_or("", |(_, b)| b);
        } else if let Some(r) = rest.strip_prefix("<!") {
            rest = r.split_once('>').map_or("", |(_, b)| b);
        } else {
            break;
        }
    }
    rest.strip_prefix('<')
        .and_then(|r| r.strip_prefix(name))
        .is_some_and(|r| r.starts_with(|c: char| c.is_whitespace() || c == '>' || c == '/'))
}
