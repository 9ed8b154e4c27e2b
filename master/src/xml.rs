//! A minimal XML element tree built with quick-xml, keeping the line of every element
//! so that scene and model-description errors can name file, line and element.

use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};

use crate::error::{Error, Result};

/// One XML element: local name (namespace prefix stripped), attributes, children, line.
#[derive(Debug, Clone)]
pub struct Element {
    /// Local name, e.g. `Component` for `ssd:Component`.
    pub name: String,
    /// Attributes as (local name, unescaped value), in document order.
    pub attrs: Vec<(String, String)>,
    /// Child elements in document order.
    pub children: Vec<Element>,
    /// 1-based line of the element's start tag.
    pub line: usize,
    /// Concatenated text content (trimmed).
    pub text: String,
}

impl Element {
    /// The attribute value, if present.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Children with the given local name.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// First child with the given local name.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
}

/// A parsed document: its root element and the file it came from.
#[derive(Debug, Clone)]
pub struct Document {
    /// The file (or archive member) name, for error messages.
    pub file: PathBuf,
    /// The root element.
    pub root: Element,
}

impl Document {
    /// Reads and parses a file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Self::parse(path, &text)
    }

    /// Parses text; `file` is only used in messages.
    pub fn parse(file: &Path, text: &str) -> Result<Self> {
        let line_of = |pos: usize| {
            text.as_bytes()[..pos.min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1
        };
        let xml_err = |pos: usize, msg: String| Error::Xml {
            file: file.to_path_buf(),
            line: line_of(pos),
            message: msg,
        };
        let mut reader = quick_xml::Reader::from_str(text);
        let mut stack: Vec<Element> = Vec::new();
        let mut root: Option<Element> = None;
        loop {
            let pos = reader.buffer_position() as usize;
            let ev = reader
                .read_event()
                .map_err(|e| xml_err(reader.error_position() as usize, e.to_string()))?;
            match ev {
                Event::Start(s) => {
                    let el = start_element(&s, line_of(pos)).map_err(|m| xml_err(pos, m))?;
                    stack.push(el);
                }
                Event::Empty(s) => {
                    let el = start_element(&s, line_of(pos)).map_err(|m| xml_err(pos, m))?;
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(el),
                        None => root = Some(el),
                    }
                }
                Event::End(_) => {
                    let el = stack
                        .pop()
                        .ok_or_else(|| xml_err(pos, "unexpected end tag".into()))?;
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(el),
                        None => root = Some(el),
                    }
                }
                Event::Text(t) => {
                    if let Some(top) = stack.last_mut() {
                        let s = t.xml10_content();
                        let s = s.trim();
                        if !s.is_empty() {
                            top.text.push_str(s);
                        }
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !stack.is_empty() {
            return Err(xml_err(
                text.len(),
                format!("unclosed element <{}>", stack[0].name),
            ));
        }
        let root = root.ok_or_else(|| xml_err(0, "no root element".into()))?;
        Ok(Self {
            file: file.to_path_buf(),
            root,
        })
    }
}

fn start_element(s: &BytesStart<'_>, line: usize) -> std::result::Result<Element, String> {
    let name = s.local_name().as_ref().to_string();
    let mut attrs = Vec::new();
    for a in s.attributes() {
        let a = a.map_err(|e| e.to_string())?;
        if a.key.as_ref().starts_with("xmlns") {
            continue;
        }
        let key = a.key.local_name().as_ref().to_string();
        let raw = a.value.to_string();
        let val = quick_xml::escape::unescape(&raw)
            .map_err(|e| format!("attribute {key}: {e}"))?
            .into_owned();
        attrs.push((key, val));
    }
    Ok(Element {
        name,
        attrs,
        children: Vec::new(),
        line,
        text: String::new(),
    })
}
