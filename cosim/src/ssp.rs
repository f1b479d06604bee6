//! Reading SSP 1.0 and 2.0 system descriptions: `.ssd` files (`SystemStructureDescription`)
//! and `.ssv` parameter sets, parsed with the project's one XML tree ([`model_description::dom`])
//! into plain structs that still know the line of every element, so that [`crate::system`]
//! can point at the element at fault when it checks them against the FMUs.
//!
//! What is read: the top-level `ssd:System` with its `ssd:Elements/ssd:Component`s (name,
//! source, type, implementation, connectors), `ssd:Connections`, `ssd:ParameterBindings`
//! (inline `ssd:ParameterValues/ssv:ParameterSet` and external `.ssv` files, with
//! `prefix`), and `ssd:DefaultExperiment`. What is refused, each with its own message:
//! nested systems, signal dictionaries, connection transformations, parameter mappings,
//! binary parameters, and components that are not FMUs.
//!
//! **SSP 2.0** (`version="2.0"`, the same namespaces as 1.0: every SSP 1.0 file is an SSP 2.0
//! file) is the version that names FMI 3.0 components. Read of it: FMI 3.0's types on
//! connectors and parameters (`Float64`, `Float32`, `Int8`..`UInt64` beside 1.0's `Real`
//! and `Integer`); array connectors (`ssc:Dimension` children: the connector names an FMI
//! 3.0 array variable, which [`crate::system`] expands into the elements the flat view
//! names, `q[1]`, `q[2]`, ..., and a connection between array connectors connects them
//! element by element); array parameter values (`value` a space-separated list in
//! row-major order, with the parameter's `ssc:Dimension`s); the component's
//! `implementation` (`ModelExchange`, `CoSimulation`: the interface to run it with).
//! Refused: `Clock` connectors, connections restricted by `startIndices`/`endIndices`, the
//! `ScheduledExecution` implementation. Element names are matched by
//! local name (the `ssd:`/`ssv:`/`ssc:` prefixes vary between tools); geometry, metadata
//! and annotations are ignored.

use std::path::{Path, PathBuf};

use model_description::dom::{self, Element};

use crate::component::Interface;
use crate::error::Error;

fn xml_error(file: &Path, line: usize, message: String) -> Error {
    Error::System {
        file: file.to_path_buf(),
        line: Some(line),
        message,
    }
}

/// Parses a whole XML document into its root element with the project's one line-tracking
/// XML tree ([`model_description::dom`]). `file` names it in errors.
pub(crate) fn parse_xml(text: &str, file: &Path) -> Result<Element, Error> {
    dom::parse(text).map_err(|e| Error::System {
        file: file.to_path_buf(),
        line: e.line,
        message: e.message,
    })
}

/// A value in a parameter set, as written (enumerations by item name, resolved later
/// against the FMU's type definitions).
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterValue {
    /// `ssv:Real value=".." unit=".."`.
    Real {
        /// The value.
        value: f64,
        /// The unit, if given.
        unit: Option<String>,
    },
    /// `ssv:Integer value=".."`.
    Integer(i32),
    /// `ssv:Boolean value=".."`.
    Boolean(bool),
    /// `ssv:String value=".."`.
    String(String),
    /// `ssv:Enumeration value="item"`.
    Enumeration(String),
}

/// `ssv:Parameter`.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The parameter's name (a variable name, possibly with the binding's prefix).
    pub name: String,
    /// Its value.
    pub value: ParameterValue,
    /// Where it was written.
    pub file: PathBuf,
    /// Its line.
    pub line: usize,
}

/// `ssd:ParameterBinding`, with its parameter set already read (inline or from the
/// `.ssv` file its `source` names).
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterBinding {
    /// The `prefix` attribute: stripped from parameter names before they are matched.
    pub prefix: Option<String>,
    /// The `source` attribute, if the set is external.
    pub source: Option<String>,
    /// The `sourceBase` attribute: `SSD` (default) or `component`.
    pub source_base_component: bool,
    /// The parameters, in file order; filled by [`crate::system`] for external sets.
    pub parameters: Vec<Parameter>,
    /// The line of the binding.
    pub line: usize,
}

/// `ssd:Connector`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// The connector's name (the FMU variable's name).
    pub name: String,
    /// `kind`: input, output, parameter, ...
    pub kind: String,
    /// The type element's name (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`,
    /// `Binary`, and SSP 2.0's `Float64`, `Float32`, `Int8`..`UInt64`).
    pub type_name: Option<String>,
    /// SSP 2.0's `ssc:Dimension`s, outermost first: `Some(size)`, or `None` where the size
    /// is not given (`sizeConnector`, or neither attribute). Empty: a scalar connector.
    pub dimensions: Vec<Option<u64>>,
    /// Its line.
    pub line: usize,
}

/// `ssd:Component`.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentDescription {
    /// The instance name.
    pub name: String,
    /// The `source` URI as written.
    pub source: String,
    /// The `type` MIME type (default `application/x-fmu-sharedlibrary`).
    pub mime_type: String,
    /// The `implementation` to run it with; `None` for `any` (or none given).
    pub implementation: Option<Interface>,
    /// The connectors it declares.
    pub connectors: Vec<Connector>,
    /// Its parameter bindings.
    pub bindings: Vec<ParameterBinding>,
    /// Its line.
    pub line: usize,
}

/// `ssd:Connection`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectionDescription {
    /// `startElement` (absent: a connector of the system itself).
    pub start_element: Option<String>,
    /// `startConnector`.
    pub start_connector: String,
    /// `endElement` (absent: a connector of the system itself).
    pub end_element: Option<String>,
    /// `endConnector`.
    pub end_connector: String,
    /// Its line.
    pub line: usize,
}

/// A parsed `.ssd` file.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemDescription {
    /// The file, as named in errors.
    pub file: PathBuf,
    /// The system's name.
    pub name: String,
    /// Its components, in file order (the order the master steps them in).
    pub components: Vec<ComponentDescription>,
    /// Its connections, in file order.
    pub connections: Vec<ConnectionDescription>,
    /// Bindings on the system itself: names are `component.variable` (after the prefix).
    pub bindings: Vec<ParameterBinding>,
    /// `DefaultExperiment startTime`.
    pub start_time: Option<f64>,
    /// `DefaultExperiment stopTime`.
    pub stop_time: Option<f64>,
}

fn required<'a>(e: &'a Element, attr: &str, file: &Path) -> Result<&'a str, Error> {
    e.value(attr).ok_or_else(|| {
        xml_error(
            file,
            e.line,
            format!("<{}> has no `{attr}` attribute", e.name),
        )
    })
}

fn number(e: &Element, attr: &str, file: &Path) -> Result<Option<f64>, Error> {
    match e.value(attr) {
        None => Ok(None),
        Some(text) => text.trim().parse::<f64>().map(Some).map_err(|_| {
            xml_error(
                file,
                e.line,
                format!("<{}> {attr}=\"{text}\" is not a number", e.name),
            )
        }),
    }
}

/// Reads a `.ssd` file. `label` names it in errors (e.g. `ClosedLoop.ssp/SystemStructure.ssd`).
pub fn read_ssd(path: &Path, label: &Path) -> Result<SystemDescription, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        action: "read",
        path: label.to_path_buf(),
        source,
    })?;
    parse_ssd(&text, label)
}

/// Parses the text of a `.ssd` file; `file` names it in errors.
pub fn parse_ssd(text: &str, file: &Path) -> Result<SystemDescription, Error> {
    let root = parse_xml(text, file)?;
    if root.name != "SystemStructureDescription" {
        return Err(xml_error(
            file,
            root.line,
            format!(
                "the root element is <{}>, not <ssd:SystemStructureDescription>",
                root.name
            ),
        ));
    }
    if let Some(version) = root.value("version")
        && !(version.trim().starts_with("1.") || version.trim().starts_with("2."))
    {
        return Err(xml_error(
            file,
            root.line,
            format!(
                "SSP version \"{version}\" is not supported; this master reads SSP 1.0 and 2.0"
            ),
        ));
    }
    let system = root.child("System").ok_or_else(|| {
        xml_error(
            file,
            root.line,
            "<ssd:SystemStructureDescription> has no <ssd:System>".to_owned(),
        )
    })?;
    let name = system
        .value("name")
        .or_else(|| root.value("name"))
        .unwrap_or("system")
        .to_owned();
    let mut components = Vec::new();
    if let Some(elements) = system.child("Elements") {
        for e in &elements.children {
            match e.name.as_str() {
                "Component" => components.push(component(e, file)?),
                "System" => {
                    return Err(xml_error(
                        file,
                        e.line,
                        format!(
                            "nested system `{}`: this master runs flat systems only; move its \
                             components into the top-level system",
                            e.value("name").unwrap_or("?")
                        ),
                    ));
                }
                "SignalDictionaryReference" => {
                    return Err(xml_error(
                        file,
                        e.line,
                        "signal dictionaries are not supported; connect the components \
                         directly"
                            .to_owned(),
                    ));
                }
                _ => {}
            }
        }
    }
    if components.is_empty() {
        return Err(xml_error(
            file,
            system.line,
            format!("system `{name}` has no <ssd:Component>"),
        ));
    }
    let mut connections = Vec::new();
    if let Some(list) = system.child("Connections") {
        for c in list.children_named("Connection") {
            connections.push(connection(c, file)?);
        }
    }
    let bindings = bindings(system, file)?;
    let (mut start_time, mut stop_time) = (None, None);
    if let Some(d) = root.child("DefaultExperiment") {
        start_time = number(d, "startTime", file)?;
        stop_time = number(d, "stopTime", file)?;
    }
    Ok(SystemDescription {
        file: file.to_path_buf(),
        name,
        components,
        connections,
        bindings,
        start_time,
        stop_time,
    })
}

const FMU_MIME: &str = "application/x-fmu-sharedlibrary";

fn component(e: &Element, file: &Path) -> Result<ComponentDescription, Error> {
    let name = required(e, "name", file)?.to_owned();
    let source = required(e, "source", file)?.to_owned();
    let mime_type = e.value("type").unwrap_or(FMU_MIME).to_owned();
    if mime_type != FMU_MIME {
        return Err(xml_error(
            file,
            e.line,
            format!(
                "component `{name}` has type \"{mime_type}\"; only FMUs \
                 ({FMU_MIME}) can be run (nested .ssd systems are not supported)"
            ),
        ));
    }
    let implementation = match e.value("implementation").map(str::trim) {
        None | Some("any") => None,
        Some("ModelExchange") => Some(Interface::ModelExchange),
        Some("CoSimulation") => Some(Interface::CoSimulation),
        Some(other) => {
            return Err(xml_error(
                file,
                e.line,
                format!(
                    "component `{name}` has implementation=\"{other}\"; this master runs FMUs \
                     as ModelExchange or CoSimulation (or \"any\")"
                ),
            ));
        }
    };
    let mut connectors = Vec::new();
    if let Some(list) = e.child("Connectors") {
        for c in list.children_named("Connector") {
            let connector_name = required(c, "name", file)?;
            if let Some(clock) = c.children.iter().find(|t| t.name == "Clock") {
                return Err(xml_error(
                    file,
                    clock.line,
                    format!(
                        "connector `{name}.{connector_name}`: clocks (<ssc:Clock>) are not \
                         supported"
                    ),
                ));
            }
            let type_name = c
                .children
                .iter()
                .find(|t| is_value_type(&t.name))
                .map(|t| t.name.clone());
            connectors.push(Connector {
                name: connector_name.to_owned(),
                kind: required(c, "kind", file)?.to_owned(),
                type_name,
                dimensions: dimensions(c, file)?,
                line: c.line,
            });
        }
    }
    Ok(ComponentDescription {
        name,
        source,
        mime_type,
        implementation,
        connectors,
        bindings: bindings(e, file)?,
        line: e.line,
    })
}

/// The type elements of connectors and parameters: SSP 1.0's, and FMI 3.0's of SSP 2.0.
fn is_value_type(name: &str) -> bool {
    matches!(
        name,
        "Real"
            | "Integer"
            | "Boolean"
            | "String"
            | "Enumeration"
            | "Binary"
            | "Float64"
            | "Float32"
            | "Int8"
            | "UInt8"
            | "Int16"
            | "UInt16"
            | "Int32"
            | "UInt32"
            | "Int64"
            | "UInt64"
    )
}

/// The `ssc:Dimension` children of `e` (SSP 2.0), outermost first.
fn dimensions(e: &Element, file: &Path) -> Result<Vec<Option<u64>>, Error> {
    e.children_named("Dimension")
        .map(|d| match (d.value("size"), d.value("sizeConnector")) {
            (Some(_), Some(_)) => Err(xml_error(
                file,
                d.line,
                "<ssc:Dimension> has both `size` and `sizeConnector`".to_owned(),
            )),
            (Some(text), None) => text.trim().parse::<u64>().map(Some).map_err(|_| {
                xml_error(
                    file,
                    d.line,
                    format!("<ssc:Dimension> size=\"{text}\" is not a non-negative integer"),
                )
            }),
            (None, _) => Ok(None),
        })
        .collect()
}

fn connection(c: &Element, file: &Path) -> Result<ConnectionDescription, Error> {
    if let Some(t) = c
        .children
        .iter()
        .find(|t| t.name.ends_with("Transformation"))
    {
        return Err(xml_error(
            file,
            t.line,
            format!(
                "connection {}.{} → {}.{}: <{}> is not supported; connections pass values \
                 unchanged",
                c.value("startElement").unwrap_or(""),
                c.value("startConnector").unwrap_or("?"),
                c.value("endElement").unwrap_or(""),
                c.value("endConnector").unwrap_or("?"),
                t.name
            ),
        ));
    }
    for attr in ["startIndices", "endIndices"] {
        if let Some(indices) = c.value(attr) {
            return Err(xml_error(
                file,
                c.line,
                format!(
                    "connection {}.{} → {}.{}: {attr}=\"{indices}\" is not supported (SSP 2.0 \
                     does not say whether its indices count from 0 or 1); connect whole array \
                     connectors, or declare the elements as connectors of their own",
                    c.value("startElement").unwrap_or(""),
                    c.value("startConnector").unwrap_or("?"),
                    c.value("endElement").unwrap_or(""),
                    c.value("endConnector").unwrap_or("?"),
                ),
            ));
        }
    }
    Ok(ConnectionDescription {
        start_element: c.value("startElement").map(str::to_owned),
        start_connector: required(c, "startConnector", file)?.to_owned(),
        end_element: c.value("endElement").map(str::to_owned),
        end_connector: required(c, "endConnector", file)?.to_owned(),
        line: c.line,
    })
}

fn bindings(owner: &Element, file: &Path) -> Result<Vec<ParameterBinding>, Error> {
    let mut out = Vec::new();
    let Some(list) = owner.child("ParameterBindings") else {
        return Ok(out);
    };
    for b in list.children_named("ParameterBinding") {
        if let Some(t) = b.value("type")
            && t != "application/x-ssp-parameter-set"
        {
            return Err(xml_error(
                file,
                b.line,
                format!(
                    "parameter binding of type \"{t}\": only SSP parameter sets \
                     (application/x-ssp-parameter-set) are supported"
                ),
            ));
        }
        if let Some(m) = b.child("ParameterMapping") {
            return Err(xml_error(
                file,
                m.line,
                "<ssd:ParameterMapping> is not supported; name the variables in the \
                 parameter set directly"
                    .to_owned(),
            ));
        }
        let source = b.value("source").map(str::to_owned);
        let source_base_component = match b.value("sourceBase") {
            None | Some("SSD") => false,
            Some("component") => true,
            Some(other) => {
                return Err(xml_error(
                    file,
                    b.line,
                    format!("sourceBase=\"{other}\" is neither \"SSD\" nor \"component\""),
                ));
            }
        };
        let mut parameters = Vec::new();
        if let Some(values) = b.child("ParameterValues") {
            let set = values.child("ParameterSet").ok_or_else(|| {
                xml_error(
                    file,
                    values.line,
                    "<ssd:ParameterValues> holds no <ssv:ParameterSet>".to_owned(),
                )
            })?;
            parameters = parameter_set(set, file)?;
        } else if source.is_none() {
            return Err(xml_error(
                file,
                b.line,
                "<ssd:ParameterBinding> has neither a `source` nor inline \
                 <ssd:ParameterValues>"
                    .to_owned(),
            ));
        }
        out.push(ParameterBinding {
            prefix: b.value("prefix").map(str::to_owned),
            source,
            source_base_component,
            parameters,
            line: b.line,
        });
    }
    Ok(out)
}

/// Reads the parameters of an `ssv:ParameterSet` element.
fn parameter_set(set: &Element, file: &Path) -> Result<Vec<Parameter>, Error> {
    let mut out = Vec::new();
    let Some(list) = set.child("Parameters") else {
        return Ok(out);
    };
    for p in list.children_named("Parameter") {
        let name = required(p, "name", file)?.to_owned();
        let Some(v) = p.children.iter().find(|c| is_value_type(&c.name)) else {
            return Err(xml_error(
                file,
                p.line,
                format!("parameter `{name}` has no value element (ssv:Real, ssv:Integer, ...)"),
            ));
        };
        let text = required(v, "value", file)?;
        let shape = dimensions(p, file)?;
        if shape.is_empty() {
            out.push(Parameter {
                value: parameter_value(v, &name, text, file)?,
                name,
                file: file.to_path_buf(),
                line: p.line,
            });
            continue;
        }
        // An array parameter (SSP 2.0): one value per element, row-major, named as the
        // flat view of FMI 3.0 names the elements.
        let sizes: Vec<usize> = shape
            .iter()
            .map(|d| d.and_then(|n| usize::try_from(n).ok()))
            .collect::<Option<_>>()
            .ok_or_else(|| {
                xml_error(
                    file,
                    p.line,
                    format!("array parameter `{name}`: every <ssc:Dimension> needs a `size`"),
                )
            })?;
        if matches!(v.name.as_str(), "String" | "Binary") {
            return Err(xml_error(
                file,
                v.line,
                format!(
                    "array parameter `{name}`: {} arrays are not supported",
                    v.name
                ),
            ));
        }
        let names = model_description::fmi3::element_names(&name, &sizes).ok_or_else(|| {
            xml_error(
                file,
                p.line,
                format!("array parameter `{name}` is too large"),
            )
        })?;
        let values: Vec<&str> = text.split_whitespace().collect();
        if values.len() != names.len() {
            return Err(xml_error(
                file,
                v.line,
                format!(
                    "array parameter `{name}` of shape {sizes:?} has {} elements but {} values",
                    names.len(),
                    values.len()
                ),
            ));
        }
        for (element, value) in names.into_iter().zip(values) {
            out.push(Parameter {
                value: parameter_value(v, &element, value, file)?,
                name: element,
                file: file.to_path_buf(),
                line: p.line,
            });
        }
    }
    Ok(out)
}

/// The value of `v` (`ssv:Real`, ...) given as `text`, for parameter `name`.
fn parameter_value(
    v: &Element,
    name: &str,
    text: &str,
    file: &Path,
) -> Result<ParameterValue, Error> {
    let bad = |what: &str| {
        xml_error(
            file,
            v.line,
            format!("parameter `{name}`: value=\"{text}\" is not {what}"),
        )
    };
    Ok(match v.name.as_str() {
        "Real" | "Float64" | "Float32" => ParameterValue::Real {
            value: text.trim().parse().map_err(|_| bad("a number"))?,
            unit: v.value("unit").map(str::to_owned),
        },
        "Integer" | "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64"
        | "UInt64" => {
            let wide: i64 = text.trim().parse().map_err(|_| bad("an integer"))?;
            ParameterValue::Integer(i32::try_from(wide).map_err(|_| {
                bad("an integer in the range of a 32-bit Integer (what this master sets)")
            })?)
        }
        "Boolean" => ParameterValue::Boolean(match text.trim() {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad("a boolean (true, false, 1, 0)")),
        }),
        "String" => ParameterValue::String(text.to_owned()),
        "Enumeration" => ParameterValue::Enumeration(text.trim().to_owned()),
        _ => {
            return Err(xml_error(
                file,
                v.line,
                format!("parameter `{name}`: Binary parameters are not supported"),
            ));
        }
    })
}

/// Reads a `.ssv` file (`ssv:ParameterSet`). `label` names it in errors.
pub fn read_ssv(path: &Path, label: &Path) -> Result<Vec<Parameter>, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        action: "read",
        path: label.to_path_buf(),
        source,
    })?;
    parse_ssv(&text, label)
}

/// Parses the text of a `.ssv` file (`ssv:ParameterSet`); `file` names it in errors.
pub fn parse_ssv(text: &str, file: &Path) -> Result<Vec<Parameter>, Error> {
    let root = parse_xml(text, file)?;
    if root.name != "ParameterSet" {
        return Err(xml_error(
            file,
            root.line,
            format!(
                "the root element is <{}>, not <ssv:ParameterSet>",
                root.name
            ),
        ));
    }
    parameter_set(&root, file)
}

/// Turns a `source` URI of an SSD into a relative or absolute path: strips a `file:`
/// scheme and decodes `%XX` escapes. Other schemes (`http:` ...) are refused.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        // file:///abs/path (empty authority) or file://localhost/abs/path
        r.strip_prefix("localhost").unwrap_or(r)
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else {
        if let Some(colon) = uri.find(':') {
            let scheme = &uri[..colon];
            if colon > 1
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
            {
                return Err(format!(
                    "the URI scheme `{scheme}:` is not supported (only relative paths and file:)"
                ));
            }
        }
        uri
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            match hex {
                Some(b) => {
                    out.push(b);
                    i += 3;
                    continue;
                }
                None => return Err(format!("bad %-escape in `{uri}`")),
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let text = String::from_utf8(out).map_err(|_| format!("`{uri}` is not UTF-8"))?;
    if text.is_empty() {
        return Err("the source is empty".to_owned());
    }
    Ok(PathBuf::from(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A%20B.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="2.5" unit="m"/></ssv:Parameter>
                  <ssv:Parameter name="mode"><ssv:Enumeration value="fast"/></ssv:Parameter>
                  <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="b.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="1" stopTime="3.5"/>
</ssd:SystemStructureDescription>
"#;

    #[test]
    fn reads_components_connections_bindings_and_experiment() {
        let d = parse_ssd(SSD, Path::new("x.ssd")).expect("parses");
        assert_eq!(d.name, "S");
        assert_eq!(d.components.len(), 2);
        assert_eq!(d.components[0].source, "resources/A%20B.fmu");
        assert_eq!(
            d.components[0].connectors[0].type_name.as_deref(),
            Some("Real")
        );
        let params = &d.components[0].bindings[0].parameters;
        assert_eq!(params.len(), 3);
        assert_eq!(
            params[0].value,
            ParameterValue::Real {
                value: 2.5,
                unit: Some("m".to_owned())
            }
        );
        assert_eq!(
            params[1].value,
            ParameterValue::Enumeration("fast".to_owned())
        );
        assert_eq!(params[2].value, ParameterValue::Boolean(true));
        assert_eq!(d.connections[0].end_connector, "u");
        assert_eq!(d.connections[0].line, 28);
        assert_eq!((d.start_time, d.stop_time), (Some(1.0), Some(3.5)));
        assert_eq!(
            uri_to_path(&d.components[0].source).expect("path"),
            PathBuf::from("resources/A B.fmu")
        );
    }

    #[test]
    fn refusals_name_the_line() {
        let nested = SSD.replace(
            r#"<ssd:Component name="b" source="b.fmu"/>"#,
            r#"<ssd:System name="inner"/>"#,
        );
        let e = parse_ssd(&nested, Path::new("x.ssd")).expect_err("nested");
        assert!(
            e.to_string().starts_with("x.ssd:25: nested system `inner`"),
            "{e}"
        );
        let broken = SSD.replace("</ssd:Elements>", "");
        let e = parse_ssd(&broken, Path::new("x.ssd")).expect_err("malformed");
        assert!(
            e.to_string()
                .starts_with("x.ssd:6: element <ssd:Elements> is not closed"),
            "{e}"
        );
        // Deep nesting is refused with its line, not a stack overflow.
        let deep = format!("<a>{}{}</a>", "<b>".repeat(150_000), "</b>".repeat(150_000));
        let e = parse_ssd(&deep, Path::new("deep.ssd")).expect_err("too deep");
        assert!(
            e.to_string()
                .starts_with("deep.ssd:1: elements nest deeper than 256 levels"),
            "{e}"
        );
        let bad_number = SSD.replace("stopTime=\"3.5\"", "stopTime=\"soon\"");
        let e = parse_ssd(&bad_number, Path::new("x.ssd")).expect_err("bad number");
        assert!(
            e.to_string().contains("stopTime=\"soon\" is not a number"),
            "{e}"
        );
        let transform = SSD.replace(
            r#"endConnector="u"/>"#,
            r#"endConnector="u"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#,
        );
        let e = parse_ssd(&transform, Path::new("x.ssd")).expect_err("transformation");
        assert!(e.to_string().contains("LinearTransformation"), "{e}");
    }

    /// An SSP 2.0 description as fmu-pack writes it for FMI 3.0 components, with what SSP 2.0
    /// adds: array connectors, FMI 3.0 types, the implementation, an array parameter value.
    const SSD2: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="2.0" name="L">
  <ssd:System name="L">
    <ssd:Elements>
      <ssd:Component name="plant" source="resources/P.fmu" implementation="ModelExchange">
        <ssd:Connectors>
          <ssd:Connector name="q" kind="output"><ssc:Float64/><ssc:Dimension size="3"/></ssd:Connector>
          <ssd:Connector name="n" kind="input"><ssc:UInt16/><ssc:Dimension sizeConnector="m"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="2.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="A"><ssv:Float64 value="1 2.5 3 4 5 6"/><ssc:Dimension size="2"/><ssc:Dimension size="3"/></ssv:Parameter>
                  <ssv:Parameter name="k"><ssv:Int64 value="-7"/></ssv:Parameter>
                  <ssv:Parameter name="x"><ssv:Float32 value="0.5"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="controller" source="resources/C.fmu" implementation="any"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="plant" startConnector="q" endElement="controller" endConnector="q"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

    #[test]
    fn reads_ssp2_arrays_types_implementation_and_array_values() {
        let d = parse_ssd(SSD2, Path::new("l.ssd")).expect("parse SSP 2.0");
        let plant = &d.components[0];
        assert_eq!(plant.implementation, Some(Interface::ModelExchange));
        assert_eq!(d.components[1].implementation, None);
        assert_eq!(plant.connectors[0].type_name.as_deref(), Some("Float64"));
        assert_eq!(plant.connectors[0].dimensions, vec![Some(3)]);
        assert_eq!(plant.connectors[1].type_name.as_deref(), Some("UInt16"));
        assert_eq!(plant.connectors[1].dimensions, vec![None]);
        let params = &plant.bindings[0].parameters;
        let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]", "A[2,3]", "k", "x"
            ]
        );
        assert_eq!(
            params[1].value,
            ParameterValue::Real {
                value: 2.5,
                unit: None
            }
        );
        assert_eq!(params[6].value, ParameterValue::Integer(-7));
        // SSP 1.0 still reads, and its files are SSP 2.0 files: the same namespaces.
        assert!(parse_ssd(SSD, Path::new("x.ssd")).is_ok());
    }

    #[test]
    fn ssp2_refusals_name_the_line() {
        for (from, to, message) in [
            (
                r#"value="1 2.5 3 4 5 6""#,
                r#"value="1 2.5 3 4 5""#,
                "array parameter `A` of shape [2, 3] has 6 elements but 5 values",
            ),
            (
                r#"<ssc:Dimension sizeConnector="m"/>"#,
                r#"<ssc:Dimension size="2" sizeConnector="m"/>"#,
                "both `size` and `sizeConnector`",
            ),
            (
                r#"endConnector="q"/>"#,
                r#"endConnector="q" startIndices="1"/>"#,
                "startIndices=\"1\" is not supported",
            ),
            (
                r#"implementation="any""#,
                r#"implementation="ScheduledExecution""#,
                "implementation=\"ScheduledExecution\"",
            ),
            (
                r#"<ssc:UInt16/>"#,
                r#"<ssc:UInt16/><ssc:Clock name="c"/>"#,
                "clocks (<ssc:Clock>) are not supported",
            ),
            (
                r#"<ssv:Int64 value="-7"/>"#,
                r#"<ssv:Int64 value="4294967296"/>"#,
                "not an integer in the range of a 32-bit Integer",
            ),
            (
                r#"version="2.0""#,
                r#"version="3.0""#,
                "reads SSP 1.0 and 2.0",
            ),
        ] {
            assert!(SSD2.contains(from), "{from}");
            let e = parse_ssd(&SSD2.replacen(from, to, 1), Path::new("l.ssd"))
                .expect_err(message)
                .to_string();
            assert!(e.contains(message), "{message:?} not in {e}");
            assert!(e.starts_with("l.ssd:"), "{e}");
        }
    }

    #[test]
    fn uris() {
        assert_eq!(
            uri_to_path("file:///a/b.fmu").expect("ok"),
            PathBuf::from("/a/b.fmu")
        );
        assert_eq!(
            uri_to_path("file:x.fmu").expect("ok"),
            PathBuf::from("x.fmu")
        );
        assert!(uri_to_path("http://example.invalid/x.fmu").is_err());
        assert!(uri_to_path("a%zz").is_err());
    }
}
