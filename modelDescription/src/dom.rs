//! Well-formedness pass: quick-xml events → a small element tree that remembers the line of
//! every element and attribute, so that both syntax and semantic errors can point at a line.
//!
//! The one line-tracking XML tree of the project: the modelDescription reader and the SSP
//! reader (`cosim::ssp`) both parse with [`parse`]. Elements nest at most [`MAX_DEPTH`]
//! levels: no real modelDescription or SSD comes near it, and a hostile file of 10^5 nested
//! tags is refused with its line instead of overflowing the stack.

use crate::Error;
use quick_xml::Reader;
use quick_xml::events::attributes::AttrError;
use quick_xml::events::{BytesStart, Event};
use std::borrow::Cow;

/// How deep elements may nest.
pub const MAX_DEPTH: usize = 256;

/// One attribute, with the line it is on.
#[derive(Debug, Clone)]
pub struct Attr {
    /// Local name; namespaced attributes (`xmlns:*`, `xsi:*`) are dropped while parsing.
    pub name: String,
    pub value: String,
    pub line: usize,
}

/// One element: local name, attributes, children, and the line of its start tag.
#[derive(Debug, Clone)]
pub struct Element {
    /// Local name (namespace prefix stripped).
    pub name: String,
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
    pub line: usize,
}

impl Element {
    /// The attribute of that local name.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }

    /// The value of the attribute of that local name.
    pub fn value(&self, name: &str) -> Option<&str> {
        self.attr(name).map(|a| a.value.as_str())
    }

    /// The first child of that local name.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// The children of that local name.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

/// Maps byte offsets to 1-based line numbers.
struct Lines {
    starts: Vec<usize>,
}

impl Lines {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Lines { starts }
    }

    fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset).max(1)
    }

    /// [`Lines::line`] for offsets that mostly grow (a parse front to back): walks on from
    /// the last answer, `at` (a line index), and searches only when it must go back.
    fn line_from(&self, at: &mut usize, offset: usize) -> usize {
        if self.starts.get(*at).is_none_or(|&s| s > offset) {
            *at = self.line(offset).saturating_sub(1);
        }
        while self.starts.get(*at + 1).is_some_and(|&s| s <= offset) {
            *at += 1;
        }
        *at + 1
    }
}

/// Byte offset of `part` inside `whole`, if `part` is a sub-slice of it. quick-xml's `&str`
/// reader hands out slices borrowed from the input, which lets us locate attributes exactly.
fn offset_in(whole: &str, part: &[u8]) -> Option<usize> {
    let start = whole.as_ptr() as usize;
    let p = part.as_ptr() as usize;
    (p >= start && p + part.len() <= start + whole.len()).then(|| p - start)
}

/// Parses `xml` into its root element. Rejects anything that is not well-formed XML, and
/// elements nested deeper than [`MAX_DEPTH`].
pub fn parse(xml: &str) -> Result<Element, Error> {
    parse_with(xml, &[], |_, _| Ok(()))
}

/// Parses `xml` like [`parse`], but streams the long lists: each complete element whose
/// ancestors' local names are `streamed[i]` (root first) goes to `take(i, element)` instead
/// of into its parent, which is left without it. Memory then holds one such element at a
/// time rather than the tree of all of them (the 10^6 `<ScalarVariable>`s of a large
/// modelDescription). The whole document is still checked for well-formedness: an error
/// of `take` stops the parse and is returned as is.
pub fn parse_with(
    xml: &str,
    streamed: &[&[&str]],
    mut take: impl FnMut(usize, Element) -> Result<(), Error>,
) -> Result<Element, Error> {
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let lines = Lines::new(xml);
    let mut reader = Reader::from_str(xml);
    {
        let config = reader.config_mut();
        // End names are matched here, so the error can name both the open and the close tag.
        config.check_end_names = false;
        config.check_comments = true;
        config.expand_empty_elements = false;
        config.trim_text(false);
    }
    // Open elements with their raw qualified names, for matching end tags: slices of `xml`
    // (quick-xml's `&str` reader lends them), copied only if one is not.
    let mut stack: Vec<(Cow<'_, [u8]>, Element)> = Vec::new();
    let mut root: Option<Element> = None;
    let mut cursor = 0;

    loop {
        let pos = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let event = match reader.read_event() {
            Ok(ev) => ev,
            Err(e) => {
                let at = usize::try_from(reader.error_position()).unwrap_or(pos);
                return Err(Error::at(lines.line(at), format!("malformed XML: {e}")));
            }
        };
        let line = lines.line_from(&mut cursor, pos);
        match event {
            Event::Start(start) => {
                if stack.is_empty() && root.is_some() {
                    return Err(Error::at(line, "more than one root element"));
                }
                if stack.len() >= MAX_DEPTH {
                    return Err(Error::at(
                        line,
                        format!("elements nest deeper than {MAX_DEPTH} levels"),
                    ));
                }
                let element = element(xml, &lines, &mut cursor, &reader, &start, line)?;
                let name = start.name();
                let qname = match offset_in(xml, name.as_ref()) {
                    Some(o) => Cow::Borrowed(&xml.as_bytes()[o..o + name.as_ref().len()]),
                    None => Cow::Owned(name.as_ref().to_vec()),
                };
                stack.push((qname, element));
            }
            Event::Empty(start) => {
                if stack.is_empty() && root.is_some() {
                    return Err(Error::at(line, "more than one root element"));
                }
                let element = element(xml, &lines, &mut cursor, &reader, &start, line)?;
                attach(&mut stack, &mut root, element, streamed, &mut take)?;
            }
            Event::End(end) => {
                let close = || String::from_utf8_lossy(end.name().as_ref()).into_owned();
                match stack.pop() {
                    None => {
                        return Err(Error::at(
                            line,
                            format!("end tag </{}> without a matching start tag", close()),
                        ));
                    }
                    Some((qname, element)) if *qname == *end.name().as_ref() => {
                        attach(&mut stack, &mut root, element, streamed, &mut take)?;
                    }
                    Some((qname, element)) => {
                        // If the end tag closes an ancestor, this element was left open;
                        // otherwise the end tag itself is the stray one.
                        let close = close();
                        if !stack.iter().any(|(q, _)| **q == *end.name().as_ref()) {
                            return Err(Error::at(
                                line,
                                format!(
                                    "end tag </{close}> does not match the open element <{}> (line {})",
                                    String::from_utf8_lossy(&qname),
                                    element.line
                                ),
                            ));
                        }
                        return Err(Error::at(
                            element.line,
                            format!(
                                "element <{}> is not closed: found </{close}> on line {line} instead",
                                String::from_utf8_lossy(&qname)
                            ),
                        ));
                    }
                }
            }
            Event::Text(text) => {
                // Entities must be valid even where the text itself is ignored.
                let raw = String::from_utf8_lossy(&text);
                if let Err(e) = quick_xml::escape::unescape(&raw) {
                    return Err(Error::at(line, format!("malformed XML: {e}")));
                }
                if stack.is_empty() && !raw.trim().is_empty() {
                    let lead = raw.len() - raw.trim_start().len();
                    return Err(Error::at(
                        lines.line(pos + lead),
                        "text outside the root element",
                    ));
                }
            }
            Event::CData(_) => {
                if stack.is_empty() {
                    return Err(Error::at(line, "CDATA outside the root element"));
                }
            }
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => {
                if let Some((qname, element)) = stack.last() {
                    return Err(Error::at(
                        element.line,
                        format!(
                            "element <{}> is not closed (unexpected end of document on line {})",
                            String::from_utf8_lossy(qname),
                            lines.line(xml.len())
                        ),
                    ));
                }
                return root.ok_or_else(|| {
                    Error::at(lines.line(xml.len()), "document has no root element")
                });
            }
        }
    }
}

/// Puts a complete element into its parent, or hands it to `take` if its ancestors are one
/// of the `streamed` paths.
fn attach(
    stack: &mut [(Cow<'_, [u8]>, Element)],
    root: &mut Option<Element>,
    element: Element,
    streamed: &[&[&str]],
    take: &mut impl FnMut(usize, Element) -> Result<(), Error>,
) -> Result<(), Error> {
    let slot = streamed.iter().position(|path| {
        path.len() == stack.len()
            && stack
                .iter()
                .zip(path.iter())
                .all(|((_, open), name)| open.name == *name)
    });
    if let Some(slot) = slot {
        return take(slot, element);
    }
    match stack.last_mut() {
        Some((_, parent)) => parent.children.push(element),
        None => *root = Some(element),
    }
    Ok(())
}

fn element(
    xml: &str,
    lines: &Lines,
    cursor: &mut usize,
    reader: &Reader<&[u8]>,
    start: &BytesStart<'_>,
    line: usize,
) -> Result<Element, Error> {
    let name = String::from_utf8_lossy(start.local_name().as_ref()).into_owned();
    let tag_offset = offset_in(xml, start);
    // Most elements of a modelDescription or SSD have a few attributes: one allocation.
    let mut attrs = Vec::with_capacity(8);
    for attr in start.attributes() {
        let attr = match attr {
            Ok(a) => a,
            Err(e) => {
                let rel = match e {
                    AttrError::ExpectedEq(p)
                    | AttrError::ExpectedValue(p)
                    | AttrError::UnquotedValue(p)
                    | AttrError::ExpectedQuote(p, _)
                    | AttrError::Duplicated(p, _) => p,
                };
                let at = tag_offset.map_or(line, |o| lines.line(o + rel));
                return Err(Error::at(
                    at,
                    format!("malformed XML: bad attribute in <{name}>: {e}"),
                ));
            }
        };
        let key = attr.key;
        let attr_line = offset_in(xml, key.as_ref()).map_or(line, |o| lines.line_from(cursor, o));
        // Namespace declarations and namespaced attributes (xsi:noNamespaceSchemaLocation, ...)
        // carry nothing FMI defines.
        if key.as_ref() == b"xmlns" || key.prefix().is_some() {
            continue;
        }
        let attr_name = String::from_utf8_lossy(key.local_name().as_ref()).into_owned();
        let value = attr
            .decode_and_unescape_value(reader.decoder())
            .map_err(|e| {
                Error::at(
                    attr_line,
                    format!("malformed XML: attribute {attr_name} of <{name}>: {e}"),
                )
            })?
            .into_owned();
        attrs.push(Attr {
            name: attr_name,
            value,
            line: attr_line,
        });
    }
    Ok(Element {
        name,
        attrs,
        children: Vec::new(),
        line,
    })
}

/// Decodes file bytes to text: UTF-8 (BOM optional), UTF-16 with BOM, or Latin-1 when the XML
/// declaration says ISO-8859-1 / Latin-1 / Windows-1252 (Windows-1252 is approximated by
/// Latin-1, which differs only in rarely used punctuation in 0x80..0x9F).
/// Takes the bytes, so that UTF-8 text (the usual case) becomes the `String` without a copy.
pub(crate) fn decode_bytes(mut bytes: Vec<u8>) -> Result<String, String> {
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        bytes.drain(..3);
        return String::from_utf8(bytes).map_err(|e| format!("invalid UTF-8: {}", e.utf8_error()));
    }
    if let Some(rest) = bytes.strip_prefix(&[0xFF, 0xFE]) {
        return utf16(rest, u16::from_le_bytes);
    }
    if let Some(rest) = bytes.strip_prefix(&[0xFE, 0xFF]) {
        return utf16(rest, u16::from_be_bytes);
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(200)]).to_ascii_lowercase();
    let declared_latin1 = head.starts_with("<?xml")
        && head.split("?>").next().is_some_and(|decl| {
            ["iso-8859-1", "latin1", "latin-1", "windows-1252", "cp1252"]
                .iter()
                .any(|enc| decl.contains(enc))
        });
    match String::from_utf8(bytes) {
        Ok(s) => Ok(s),
        Err(e) if declared_latin1 => Ok(e.as_bytes().iter().map(|&b| char::from(b)).collect()),
        Err(e) => Err(format!("invalid UTF-8: {}", e.utf8_error())),
    }
}

fn utf16(bytes: &[u8], to_u16: fn([u8; 2]) -> u16) -> Result<String, String> {
    if !bytes.len().is_multiple_of(2) {
        return Err("invalid UTF-16: odd number of bytes".into());
    }
    let units: Vec<u16> = bytes
        .chunks_exact(2)
        .map(|c| to_u16([c[0], c[1]]))
        .collect();
    String::from_utf16(&units).map_err(|e| format!("invalid UTF-16: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_one_based() {
        let l = Lines::new("a\nb\n\nc");
        assert_eq!(l.line(0), 1);
        assert_eq!(l.line(1), 1);
        assert_eq!(l.line(2), 2);
        assert_eq!(l.line(4), 3);
        assert_eq!(l.line(5), 4);
        assert_eq!(l.line(100), 4);
    }

    #[test]
    fn attribute_lines_are_exact() {
        let xml = "<?xml version=\"1.0\"?>\n<root\n  a=\"1\"\n  xmlns:xsi=\"x\"\n  b=\"2\"/>";
        let root = parse(xml).unwrap();
        assert_eq!(root.line, 2);
        assert_eq!(root.attr("a").unwrap().line, 3);
        assert_eq!(root.attr("b").unwrap().line, 5);
        assert!(root.attr("xsi").is_none());
        assert_eq!(root.attrs.len(), 2);
    }

    #[test]
    fn mismatched_end_points_at_open_tag() {
        let xml = "<a>\n<b>\n<c/>\n</a>";
        let e = parse(xml).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(
            e.message.contains("<b>") && e.message.contains("line 4"),
            "{e}"
        );
    }

    #[test]
    fn latin1_decoding() {
        let bytes = b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?><a d=\"\xb0C\"/>";
        let text = decode_bytes(bytes.to_vec()).unwrap();
        assert!(text.contains("\u{b0}C"));
        let utf8_bad = b"<a d=\"\xb0C\"/>";
        assert!(decode_bytes(utf8_bad.to_vec()).is_err());
    }
}
