//! A reader for the flat YAML subset that ROS map files use.
//!
//! Accepted: one top-level mapping of `key: value` lines; values that are plain or quoted scalars,
//! one-line flow sequences (`[x, y, yaw]`) or block sequences (`- x` lines); `#` comments; a leading
//! `---` and a closing `...`. Anything else (nested mappings, block scalars, anchors, tags...) is
//! accepted under keys nobody asks for and reported only when a key that is read holds it, so extra
//! keys from other tools never break loading.

use crate::error::{MapError, MapErrorKind, Position};

/// A scalar as written, with where its text starts.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scalar {
    pub(crate) text: String,
    pub(crate) position: Position,
}

/// A top-level value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    /// `key:` with nothing after it, `~` or `null`.
    Null(Position),
    Scalar(Scalar),
    Sequence(Vec<Scalar>, Position),
    /// Valid-looking YAML outside the subset (nested mapping, block scalar...): only an error if read.
    Unsupported {
        what: &'static str,
        position: Position,
    },
    /// Malformed text under this key: only an error if read.
    Invalid {
        problem: String,
        position: Position,
    },
}

/// One `key: value` entry of the top-level mapping.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub(crate) key: String,
    pub(crate) line: usize,
    pub(crate) value: Value,
}

fn syntax_error(problem: impl Into<String>, position: Position) -> MapError {
    MapError::at(MapErrorKind::YamlSyntax { problem: problem.into() }, position)
}

/// 1-based character column of byte offset `byte_index` in `line`.
fn column_of(line: &str, byte_index: usize) -> usize {
    1 + line.get(..byte_index).map_or(0, |head| head.chars().count())
}

/// A line without its comment and trailing whitespace; `#` starts a comment at the start of the
/// line or after whitespace, outside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut previous: Option<char> = None;
    let mut chars = line.char_indices().peekable();
    while let Some((index, c)) = chars.next() {
        match quote {
            Some('"') if c == '\\' => {
                chars.next();
            }
            Some(open) if c == open => {
                if open == '\'' && chars.peek().map(|&(_, next)| next) == Some('\'') {
                    chars.next();
                } else {
                    quote = None;
                }
            }
            Some(_) => {}
            None => {
                let at_token_start = previous.is_none_or(|p| p.is_whitespace() || matches!(p, '[' | ',' | '{' | ':'));
                if c == '#' && previous.is_none_or(char::is_whitespace) {
                    return line.get(..index).unwrap_or(line).trim_end();
                }
                if (c == '"' || c == '\'') && at_token_start {
                    quote = Some(c);
                }
            }
        }
        previous = Some(c);
    }
    line.trim_end()
}

fn indentation(line: &str) -> usize {
    line.len() - line.trim_start_matches([' ', '\t']).len()
}

/// Parses the top-level mapping into entries, in file order.
pub(crate) fn parse_flat_mapping(text: &str) -> Result<Vec<Entry>, MapError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<(usize, &str)> = text
        .split('\n')
        .enumerate()
        .map(|(index, line)| (index + 1, strip_comment(line.strip_suffix('\r').unwrap_or(line))))
        .collect();
    let mut entries = Vec::new();
    let mut in_document = false;
    let mut index = 0;
    while let Some(&(line_number, line)) = lines.get(index) {
        index += 1;
        if line.is_empty() || line.trim_start().is_empty() {
            continue;
        }
        if line == "---" || line.starts_with("--- ") {
            if in_document {
                return Err(syntax_error("multiple YAML documents are not supported", Position::new(line_number, 1)));
            }
            if line.len() > 3 {
                return Err(syntax_error("content after `---` is not supported", Position::new(line_number, 5)));
            }
            in_document = true;
            continue;
        }
        if line == "..." {
            break;
        }
        if line.starts_with('%') && !in_document && entries.is_empty() {
            continue; // a directive such as `%YAML 1.2`
        }
        in_document = true;
        let indent = indentation(line);
        if indent > 0 {
            return Err(syntax_error("unexpected indentation", Position::new(line_number, column_of(line, indent))));
        }
        let (key, value_start) = split_key(line, line_number)?;
        // The block under this key: following lines that are indented or are `- item` lines.
        let block_start = index;
        while let Some(&(_, next)) = lines.get(index) {
            let blank = next.trim_start().is_empty();
            if blank || indentation(next) > 0 || next == "-" || next.starts_with("- ") {
                index += 1;
            } else {
                break;
            }
        }
        let block: Vec<(usize, &str)> = lines
            .get(block_start..index)
            .unwrap_or_default()
            .iter()
            .copied()
            .filter(|(_, l)| !l.trim_start().is_empty())
            .collect();
        let inline = line.get(value_start..).unwrap_or_default();
        let value_position = Position::new(line_number, column_of(line, value_start));
        let value = if inline.is_empty() {
            block_value(&block, value_position)
        } else if block.is_empty() {
            inline_value(inline, value_position)
        } else {
            Value::Unsupported { what: "a multi-line value", position: value_position }
        };
        entries.push(Entry { key, line: line_number, value });
    }
    Ok(entries)
}

/// Splits `key: rest`; returns the key and the byte offset where the value text starts.
fn split_key(line: &str, line_number: usize) -> Result<(String, usize), MapError> {
    let not_mapping = || syntax_error("expected a `key: value` line", Position::new(line_number, 1));
    if line.starts_with(['-', '[', '{', '?', '|', '>', '&', '*', '!', ',', ']', '}']) {
        return Err(not_mapping());
    }
    let (key, after_key) = if line.starts_with(['"', '\'']) {
        let (key, end) =
            quoted_scalar(line, 0).map_err(|problem| syntax_error(problem, Position::new(line_number, 1)))?;
        let rest = line.get(end..).unwrap_or_default();
        let colon = end + (rest.len() - rest.trim_start().len());
        if !line.get(colon..).unwrap_or_default().starts_with(':') {
            return Err(not_mapping());
        }
        (key, colon + 1)
    } else {
        let colon = line
            .char_indices()
            .find(|&(i, c)| {
                c == ':' && line.get(i + 1..).is_none_or(|rest| rest.is_empty() || rest.starts_with([' ', '\t']))
            })
            .map(|(i, _)| i)
            .ok_or_else(not_mapping)?;
        let key = line.get(..colon).unwrap_or_default().trim_end();
        if key.is_empty() {
            return Err(not_mapping());
        }
        (key.to_owned(), colon + 1)
    };
    let rest = line.get(after_key..).unwrap_or_default();
    if !(rest.is_empty() || rest.starts_with([' ', '\t'])) {
        return Err(not_mapping());
    }
    let value_start = after_key + (rest.len() - rest.trim_start().len());
    Ok((key, value_start))
}

/// Reads a quoted scalar starting at byte `start` of `text`; returns its value and the end offset.
fn quoted_scalar(text: &str, start: usize) -> Result<(String, usize), String> {
    let mut chars = text.get(start..).unwrap_or_default().char_indices();
    let Some((_, quote)) = chars.next() else {
        return Err("expected a quoted string".to_owned());
    };
    let mut value = String::new();
    while let Some((offset, c)) = chars.next() {
        if c == quote {
            if quote == '\'' && text.get(start + offset + 1..).is_some_and(|rest| rest.starts_with('\'')) {
                chars.next();
                value.push('\'');
                continue;
            }
            return Ok((value, start + offset + 1));
        }
        if quote == '"' && c == '\\' {
            let escaped = match chars.next().map(|(_, e)| e) {
                Some('n') => '\n',
                Some('t') => '\t',
                Some('r') => '\r',
                Some('0') => '\0',
                Some(e @ ('\\' | '"' | '/' | ' ')) => e,
                Some(other) => return Err(format!("unsupported escape `\\{other}` in a quoted string")),
                None => break,
            };
            value.push(escaped);
        } else {
            value.push(c);
        }
    }
    Err("unterminated quoted string (quoted strings must end on their line)".to_owned())
}

/// A scalar token: quoted (the whole token) or plain.
fn scalar_token(token: &str, position: Position) -> Result<Scalar, String> {
    if token.starts_with(['"', '\'']) {
        let (text, end) = quoted_scalar(token, 0)?;
        if !token.get(end..).unwrap_or_default().trim().is_empty() {
            return Err("unexpected text after a quoted string".to_owned());
        }
        Ok(Scalar { text, position })
    } else {
        Ok(Scalar { text: token.trim().to_owned(), position })
    }
}

fn inline_value(inline: &str, position: Position) -> Value {
    let invalid = |problem: String| Value::Invalid { problem, position };
    if inline == "~" || inline == "null" || inline == "Null" || inline == "NULL" {
        return Value::Null(position);
    }
    match inline.chars().next() {
        Some('[') => flow_sequence(inline, position),
        Some('{') => Value::Unsupported { what: "a flow mapping", position },
        Some('|' | '>') => Value::Unsupported { what: "a block scalar", position },
        Some('&' | '*') => Value::Unsupported { what: "an anchor or alias", position },
        Some('!') => Value::Unsupported { what: "a tag", position },
        _ => scalar_token(inline, position).map_or_else(invalid, Value::Scalar),
    }
}

/// `[a, b, c]` on one line; items are scalars.
fn flow_sequence(inline: &str, position: Position) -> Value {
    let invalid = |problem: &str| Value::Invalid { problem: problem.to_owned(), position };
    let Some(inner) = inline.strip_prefix('[').and_then(|rest| rest.strip_suffix(']')) else {
        return invalid("a flow sequence `[...]` must close at the end of its line");
    };
    let mut items = Vec::new();
    let mut item_start = 1; // byte offset in `inline` of the current item
    let mut quote: Option<char> = None;
    let mut escaped = false;
    let mut pieces = Vec::new();
    for (offset, c) in inner.char_indices() {
        let at = offset + 1;
        match quote {
            Some(_) if escaped => escaped = false,
            Some('"') if c == '\\' => escaped = true,
            Some(open) if c == open => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None if matches!(c, '[' | ']' | '{' | '}') => return invalid("nested collections are not supported"),
            None if c == ',' => {
                pieces.push((item_start, at));
                item_start = at + 1;
            }
            None => {}
        }
    }
    pieces.push((item_start, inline.len() - 1));
    let piece_count = pieces.len();
    for (number, (start, end)) in pieces.into_iter().enumerate() {
        let raw = inline.get(start..end).unwrap_or_default();
        let token = raw.trim();
        if token.is_empty() {
            // `[]` and a trailing comma (`[1, 2,]`) are allowed; an empty middle item is not.
            if number + 1 == piece_count {
                continue;
            }
            return invalid("empty item in a flow sequence");
        }
        let token_start = start + (raw.len() - raw.trim_start().len());
        let item_position =
            Position::new(position.line, position.column + inline.get(..token_start).map_or(0, |h| h.chars().count()));
        match scalar_token(token, item_position) {
            Ok(scalar) => items.push(scalar),
            Err(problem) => return Value::Invalid { problem, position: item_position },
        }
    }
    Value::Sequence(items, position)
}

/// The value of `key:` followed by an indented block or `- item` lines.
fn block_value(block: &[(usize, &str)], key_end: Position) -> Value {
    let Some(&(first_line, first)) = block.first() else {
        return Value::Null(key_end);
    };
    let first_indent = indentation(first);
    let position = Position::new(first_line, column_of(first, first_indent));
    let mut items = Vec::new();
    for &(line_number, line) in block {
        let indent = indentation(line);
        let body = line.get(indent..).unwrap_or_default();
        if indent != first_indent || !(body == "-" || body.starts_with("- ")) {
            return Value::Unsupported { what: "a nested mapping or multi-line value", position };
        }
        let item = body.get(1..).unwrap_or_default();
        let item_offset = indent + 1 + (item.len() - item.trim_start().len());
        let item = item.trim_start();
        let item_position = Position::new(line_number, column_of(line, item_offset));
        if item == "-" || item.starts_with("- ") || item.starts_with(['[', '{', '|', '>', '&', '*', '!']) {
            return Value::Unsupported { what: "a nested collection", position: item_position };
        }
        match scalar_token(item, item_position) {
            Ok(scalar) => items.push(scalar),
            Err(problem) => return Value::Invalid { problem, position: item_position },
        }
    }
    Value::Sequence(items, position)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(text: &str) -> Vec<(String, Value)> {
        parse_flat_mapping(text).unwrap().into_iter().map(|entry| (entry.key, entry.value)).collect()
    }

    fn scalar(text: &str, line: usize, column: usize) -> Scalar {
        Scalar { text: text.to_owned(), position: Position::new(line, column) }
    }

    #[test]
    fn flat_keys_flow_and_block_sequences_comments_and_quotes() {
        let text = "---\n# map\nimage: \"my map.pgm\" # quoted\norigin: [-1.5, 2,  0.0]\nblock:\n  - 1\n  - '2'\nplain: a#b\n...\nignored: after end";
        let parsed = values(text);
        assert_eq!(parsed.len(), 4);
        assert_eq!(parsed[0], ("image".to_owned(), Value::Scalar(scalar("my map.pgm", 3, 8))));
        assert_eq!(
            parsed[1].1,
            Value::Sequence(vec![scalar("-1.5", 4, 10), scalar("2", 4, 16), scalar("0.0", 4, 20)], Position::new(4, 9))
        );
        assert_eq!(parsed[2].1, Value::Sequence(vec![scalar("1", 6, 5), scalar("2", 7, 5)], Position::new(6, 3)));
        assert_eq!(parsed[3].1, Value::Scalar(scalar("a#b", 8, 8)));
    }

    #[test]
    fn nested_and_exotic_values_are_kept_as_unsupported_not_errors() {
        let text = "extra:\n  nested: 1\n  other: [1, 2]\nlit: |\n  text\nflow: {a: 1}\ntagged: !!float 1\nbad: [1, 2\nkey: 'unterminated\n";
        let parsed = values(text);
        assert!(matches!(parsed[0].1, Value::Unsupported { .. }));
        assert!(matches!(parsed[1].1, Value::Unsupported { .. }));
        assert!(matches!(parsed[2].1, Value::Unsupported { .. }));
        assert!(matches!(parsed[3].1, Value::Unsupported { .. }));
        assert!(matches!(parsed[4].1, Value::Invalid { .. }));
        assert!(matches!(parsed[5].1, Value::Invalid { .. }));
    }

    #[test]
    fn structure_errors_have_positions() {
        let err = |text: &str| parse_flat_mapping(text).unwrap_err().to_string();
        assert_eq!(err("  image: x"), "line 1, column 3: invalid YAML: unexpected indentation");
        assert_eq!(err("just text"), "line 1, column 1: invalid YAML: expected a `key: value` line");
        assert_eq!(err("- 1\n- 2"), "line 1, column 1: invalid YAML: expected a `key: value` line");
        assert_eq!(err("a: 1\n---\nb: 2"), "line 2, column 1: invalid YAML: multiple YAML documents are not supported");
    }

    #[test]
    fn comment_needs_whitespace_before_the_hash_and_quotes_hide_it() {
        assert_eq!(strip_comment("a: 'x # y' # z"), "a: 'x # y'");
        assert_eq!(strip_comment("a: it's # z"), "a: it's");
        assert_eq!(strip_comment("# all"), "");
        assert_eq!(strip_comment("a: \"q\\\" #\" #c"), "a: \"q\\\" #\"");
    }
}
