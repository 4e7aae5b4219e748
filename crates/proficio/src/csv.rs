//! CSV text as the library's CSV files use it (population files, study files)
//! and as the front ends write their reports' tables: records split into
//! fields, fields quoted when written, errors that name the line.
//!
//! Reading: a byte-order mark is dropped; records end at a line break (`\n` or
//! `\r\n`) outside quotes; blank lines are skipped; fields are separated by
//! commas. A field may be quoted: `"..."`, with `""` for a quote, and may then
//! hold commas and line breaks; white space around a quoted field is ignored,
//! and an unquoted field is trimmed. Writing ([`field`]) quotes exactly the
//! fields that would not read back as written.

use std::borrow::Cow;

use crate::error::InputError;

/// One record: its fields and the line it starts on (from 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The line the record starts on.
    pub line: usize,
    /// Its fields, unquoted.
    pub fields: Vec<String>,
}

/// An error at a line: `line 7: message`.
pub fn line_error(line: usize, message: impl Into<String>) -> InputError {
    InputError::Invalid {
        place: format!("line {line}"),
        message: message.into(),
    }
}

impl Record {
    /// Checks that the record has as many fields as `header`, naming its
    /// line and the header's columns otherwise.
    pub fn check_width(&self, header: &Record) -> Result<(), InputError> {
        if self.fields.len() == header.fields.len() {
            return Ok(());
        }
        Err(line_error(
            self.line,
            format!(
                "expected {} fields ({}), found {}",
                header.fields.len(),
                header.fields.join(","),
                self.fields.len()
            ),
        ))
    }
}

/// The columns of a header record by lower-cased name: every name must be
/// `known` and appear once, and every name of `required` must be there;
/// `expected` says what the columns are, for the messages (`the columns are
/// ...`). Errors name the header's line.
pub fn header_index(
    header: &Record,
    known: &dyn Fn(&str) -> bool,
    required: &[&str],
    expected: &str,
) -> Result<std::collections::HashMap<String, usize>, InputError> {
    let mut index = std::collections::HashMap::new();
    for (i, name) in header.fields.iter().enumerate() {
        let name = name.to_ascii_lowercase();
        if !known(&name) {
            return Err(line_error(
                header.line,
                format!("unknown column `{name}` in the header ({expected})"),
            ));
        }
        if index.insert(name.clone(), i).is_some() {
            return Err(line_error(
                header.line,
                format!("column `{name}` appears twice in the header"),
            ));
        }
    }
    if let Some(missing) = required.iter().find(|c| !index.contains_key(**c)) {
        return Err(line_error(
            header.line,
            format!("the header has no column `{missing}` ({expected})"),
        ));
    }
    Ok(index)
}

/// Splits CSV text into its non-blank records.
pub fn records(text: &str) -> Result<Vec<Record>, InputError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut chars = text.chars().peekable();
    let mut line = 1;
    let mut out = Vec::new();
    while chars.peek().is_some() {
        let start = line;
        let mut fields = Vec::new();
        let mut field = String::new();
        // Whether the current field was quoted, and its closing quote seen.
        let mut quoted = false;
        loop {
            let c = chars.next();
            match c {
                None | Some('\n') | Some('\r') => {
                    if c == Some('\r') && chars.peek() == Some(&'\n') {
                        chars.next();
                    }
                    if c.is_some() {
                        line += 1;
                    }
                    fields.push(finish_field(field, quoted));
                    break;
                }
                Some(',') => {
                    fields.push(finish_field(std::mem::take(&mut field), quoted));
                    quoted = false;
                }
                Some('"') if !quoted && field.trim().is_empty() => {
                    quoted = true;
                    field.clear();
                    loop {
                        match chars.next() {
                            None => {
                                return Err(line_error(
                                    start,
                                    "a quoted field is not closed (a `\"` is missing)",
                                ));
                            }
                            Some('"') if chars.peek() == Some(&'"') => {
                                chars.next();
                                field.push('"');
                            }
                            Some('"') => break,
                            Some(c) => {
                                if c == '\n' {
                                    line += 1;
                                }
                                field.push(c);
                            }
                        }
                    }
                }
                Some(c) if quoted => {
                    if !c.is_whitespace() {
                        return Err(line_error(
                            line,
                            format!(
                                "unexpected `{c}` after a quoted field (write a quote inside \
                                 quotes as `\"\"`)"
                            ),
                        ));
                    }
                }
                Some(c) => field.push(c),
            }
        }
        let blank = fields.len() == 1 && fields[0].is_empty() && !quoted;
        if !blank {
            out.push(Record {
                line: start,
                fields,
            });
        }
    }
    Ok(out)
}

fn finish_field(field: String, quoted: bool) -> String {
    if quoted {
        field
    } else {
        let trimmed = field.trim();
        if trimmed.len() == field.len() {
            field
        } else {
            trimmed.to_string()
        }
    }
}

/// A field as written in a record: quoted (inner quotes doubled) when it holds a
/// comma, a quote or a line break, or starts or ends with white space.
pub fn field(text: &str) -> Cow<'_, str> {
    let needs_quotes = text.contains([',', '"', '\n', '\r'])
        || text.starts_with(char::is_whitespace)
        || text.ends_with(char::is_whitespace);
    if needs_quotes {
        Cow::Owned(format!("\"{}\"", text.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(text: &str) -> Vec<(usize, Vec<String>)> {
        records(text)
            .unwrap()
            .into_iter()
            .map(|r| (r.line, r.fields))
            .collect()
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn records_are_split_unquoted_and_numbered() {
        let text = "\u{feff}a, b ,c\r\n\n  \n\"x, y\",\"say \"\"hi\"\"\" , z\n\"two\nlines\",2,3";
        assert_eq!(
            fields(text),
            vec![
                (1, strings(&["a", "b", "c"])),
                (4, strings(&["x, y", "say \"hi\"", "z"])),
                (5, strings(&["two\nlines", "2", "3"])),
            ]
        );
        assert_eq!(fields("a,,\n"), vec![(1, strings(&["a", "", ""]))]);
        assert!(fields("").is_empty());
    }

    #[test]
    fn malformed_quotes_name_the_line() {
        let unclosed = records("a,b\n\"open,c\nd\n").unwrap_err().to_string();
        assert!(
            unclosed.starts_with("line 2: a quoted field is not closed"),
            "{unclosed}"
        );
        let after = records("a\n\"x\"y,1\n").unwrap_err().to_string();
        assert!(after.starts_with("line 2: unexpected `y`"), "{after}");
    }

    #[test]
    fn written_fields_read_back() {
        let texts = [
            "plain",
            "with, comma",
            "a \"quote\"",
            " padded ",
            "two\nlines",
            "",
        ];
        let line: Vec<String> = texts.iter().map(|t| field(t).into_owned()).collect();
        let line = format!("{}\n", line.join(","));
        assert_eq!(fields(&line), vec![(1, strings(&texts))]);
        assert!(matches!(field("plain"), Cow::Borrowed(_)));
    }
}
