//! A small HTML tree reader for the report tests: elements, attributes, text
//! with the XML entities and numeric character references, void elements, self-closing
//! SVG elements and raw-text `<style>`/`<script>`. Selectors are
//! descendant chains of `tag`, `tag.class` or `.class`. It panics on markup
//! it cannot read (an unclosed tag, a stray end tag), so a malformed report
//! fails its test instead of being half-read.

/// An element and what it contains.
#[derive(Debug, Clone)]
pub struct Element {
    pub tag: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Node>,
}

/// An element or a piece of text.
#[derive(Debug, Clone)]
pub enum Node {
    Element(Element),
    Text(String),
}

const VOID: [&str; 8] = ["meta", "br", "hr", "img", "link", "input", "col", "wbr"];
const RAW_TEXT: [&str; 2] = ["style", "script"];

fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find('&') {
        out.push_str(&rest[..at]);
        rest = &rest[at..];
        let end = rest
            .find(';')
            .unwrap_or_else(|| panic!("unterminated entity in {rest:.40}"));
        let entity = &rest[1..end];
        let numeric = |digits: &str, radix| u32::from_str_radix(digits, radix).ok().and_then(char::from_u32);
        let c = match entity {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => match entity.strip_prefix("#x").or_else(|| entity.strip_prefix("#X")) {
                Some(hex) => numeric(hex, 16),
                None => entity.strip_prefix('#').and_then(|d| numeric(d, 10)),
            },
        };
        out.push(c.unwrap_or_else(|| panic!("unknown entity &{entity};")));
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

/// Attributes of a start tag's inside (after the name).
fn attributes(mut s: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        if s.is_empty() {
            return out;
        }
        let name_end = s.find(|c: char| c == '=' || c.is_whitespace()).unwrap_or(s.len());
        let name = s[..name_end].to_ascii_lowercase();
        s = s[name_end..].trim_start();
        if let Some(after) = s.strip_prefix('=') {
            let after = after.trim_start();
            let quote = after.chars().next().expect("attribute value");
            let (value, rest) = if quote == '"' || quote == '\'' {
                let close = after[1..].find(quote).expect("closing quote") + 1;
                (&after[1..close], &after[close + 1..])
            } else {
                let end = after.find(char::is_whitespace).unwrap_or(after.len());
                (&after[..end], &after[end..])
            };
            out.push((name, unescape(value)));
            s = rest;
        } else {
            out.push((name, String::new()));
        }
    }
}

impl Element {
    /// The document's root: a pseudo-element holding the top-level nodes.
    pub fn parse(html: &str) -> Element {
        let mut stack = vec![Element {
            tag: "#document".into(),
            attributes: vec![],
            children: vec![],
        }];
        let mut rest = html;
        while !rest.is_empty() {
            let Some(at) = rest.find('<') else {
                stack.last_mut().unwrap().children.push(Node::Text(unescape(rest)));
                break;
            };
            if at > 0 {
                stack
                    .last_mut()
                    .unwrap()
                    .children
                    .push(Node::Text(unescape(&rest[..at])));
            }
            rest = &rest[at..];
            if let Some(comment) = rest.strip_prefix("<!--") {
                rest = &comment[comment.find("-->").expect("closed comment") + 3..];
                continue;
            }
            let close = rest.find('>').unwrap_or_else(|| panic!("unclosed tag {rest:.40}"));
            let inside = &rest[1..close];
            rest = &rest[close + 1..];
            if inside.starts_with('!') || inside.starts_with('?') {
                continue; // doctype, XML declaration
            }
            if let Some(name) = inside.strip_prefix('/') {
                let name = name.trim().to_ascii_lowercase();
                let open = stack.pop().unwrap();
                assert_eq!(open.tag, name, "end tag </{name}> closes <{}>", open.tag);
                stack.last_mut().unwrap().children.push(Node::Element(open));
                continue;
            }
            let self_closing = inside.ends_with('/');
            let inside = inside.trim_end_matches('/');
            let name_end = inside.find(char::is_whitespace).unwrap_or(inside.len());
            let tag = inside[..name_end].to_ascii_lowercase();
            let mut element = Element {
                tag: tag.clone(),
                attributes: attributes(&inside[name_end..]),
                children: vec![],
            };
            if self_closing || VOID.contains(&tag.as_str()) {
                stack.last_mut().unwrap().children.push(Node::Element(element));
            } else if RAW_TEXT.contains(&tag.as_str()) {
                let end_tag = format!("</{tag}>");
                let end = rest.find(&end_tag).unwrap_or_else(|| panic!("unclosed <{tag}>"));
                element.children.push(Node::Text(rest[..end].to_string()));
                rest = &rest[end + end_tag.len()..];
                stack.last_mut().unwrap().children.push(Node::Element(element));
            } else {
                stack.push(element);
            }
        }
        assert_eq!(stack.len(), 1, "unclosed <{}>", stack.last().unwrap().tag);
        stack.pop().unwrap()
    }

    /// The value of an attribute.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attributes.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_str())
    }

    /// All the text inside, in document order.
    pub fn text(&self) -> String {
        let mut out = String::new();
        for child in &self.children {
            match child {
                Node::Text(t) => out.push_str(t),
                Node::Element(e) => out.push_str(&e.text()),
            }
        }
        out
    }

    fn matches(&self, simple: &str) -> bool {
        let (tag, class) = simple.split_once('.').unwrap_or((simple, ""));
        (tag.is_empty() || self.tag == tag)
            && (class.is_empty()
                || self
                    .attr("class")
                    .is_some_and(|c| c.split_whitespace().any(|w| w == class)))
    }

    /// Every element inside, in document order.
    pub fn all(&self) -> Vec<&Element> {
        let mut out = Vec::new();
        self.descendants(&mut out);
        out
    }

    fn descendants<'a>(&'a self, out: &mut Vec<&'a Element>) {
        for child in &self.children {
            if let Node::Element(e) = child {
                out.push(e);
                e.descendants(out);
            }
        }
    }

    /// The elements matching a descendant chain such as `table.claims tbody tr`,
    /// in document order.
    pub fn select(&self, selector: &str) -> Vec<&Element> {
        let mut current = vec![self];
        for simple in selector.split_whitespace() {
            let mut next: Vec<&Element> = Vec::new();
            for scope in current {
                let mut all = Vec::new();
                scope.descendants(&mut all);
                for e in all {
                    if e.matches(simple) && !next.iter().any(|n| std::ptr::eq(*n, e)) {
                        next.push(e);
                    }
                }
            }
            current = next;
        }
        current
    }

    /// The texts of the `td` cells of each row matched by `rows`.
    pub fn cells(&self, rows: &str) -> Vec<Vec<String>> {
        self.select(rows)
            .iter()
            .map(|tr| tr.select("td").iter().map(|td| td.text()).collect())
            .collect()
    }
}

#[test]
fn reads_nested_elements_entities_void_and_raw_text() {
    let doc = Element::parse(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><style>a > b {}</style></head>\
         <body><h1 id=x>A &amp; &lt;B&gt;&apos;&#39;&#x3B1;</h1><table class=\"claims wide\"><tbody><tr><td>1</td><td>2</td></tr>\
         </tbody></table><svg><path d=\"M0 0\"/></svg></body></html>",
    );
    assert_eq!(doc.select("h1")[0].text(), "A & <B>''α");
    assert_eq!(doc.select("h1")[0].attr("id"), Some("x"));
    assert_eq!(
        doc.cells("table.claims tbody tr"),
        vec![vec!["1".to_string(), "2".to_string()]]
    );
    assert_eq!(doc.select("style")[0].text(), "a > b {}");
    assert_eq!(doc.select("svg path").len(), 1);
    assert!(doc.select("table.other").is_empty());
}

#[test]
#[should_panic(expected = "closes")]
fn refuses_a_stray_end_tag() {
    Element::parse("<p><b>x</p>");
}
