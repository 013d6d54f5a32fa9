//! The strict CSV text reading that every data file of a vehicle shares: the table files
//! (`tables.rs`), the coefficient table (`aero/coefficient_table.rs`) and the trajectory
//! file (`trajectory_file.rs`). Comma-separated, a header line naming the columns, `#`
//! comment lines and blank lines skipped, an optional UTF-8 byte-order mark, fields
//! optionally in double quotes (docs/vehicle_file.md, "Table files").

/// A CSV field without surrounding whitespace and double quotes.
pub fn field_text(f: &str) -> &str {
    let f = f.trim();
    f.strip_prefix('"')
        .and_then(|g| g.strip_suffix('"'))
        .unwrap_or(f)
        .trim()
}

/// The content lines of a CSV text with their line numbers as an editor counts them (from
/// 1, comment and blank lines included in the count): without the byte-order mark, the
/// blank lines and the `#` comment lines.
pub fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
}

/// The fields of one line, each through [`field_text`].
pub fn fields(line: &str) -> Vec<&str> {
    line.split(',').map(field_text).collect()
}

/// The header line of `lines` (the first content line): its line number and its fields.
pub fn header<'a>(lines: &mut impl Iterator<Item = (usize, &'a str)>) -> Option<(usize, Vec<&'a str>)> {
    lines.next().map(|(n, l)| (n, fields(l)))
}

/// Where a CSV line sits, for messages: `line 9 (data row 7)` (`row` from 1).
pub fn at_line(line: usize, row: usize) -> String {
    format!("line {line} (data row {row})")
}

/// The message for a data line whose field count is not the header's (`at`: [`at_line`]):
/// every row must have exactly the header's fields, used columns or not.
pub fn wrong_field_count(at: &str, fields: usize, header_fields: usize) -> String {
    if fields > header_fields {
        format!("{at} has {fields} fields but the header has {header_fields} (a decimal comma or a thousands separator? write 0.5 and 1000)")
    } else {
        format!("{at} has {fields} fields but the header has {header_fields} (every row needs a value in every column of the header)")
    }
}

/// The text of the data file `file` (relative to `base_dir`), or why it cannot be read, in
/// words that follow the file's name (`does not exist (looked for ...)`, `is a folder, not a
/// CSV file`, `cannot be read: permission denied`, `is not a UTF-8 text file (...)`): the
/// coefficient table's and the trajectory file's reader.
pub fn read_data_file(base_dir: &std::path::Path, file: &str) -> Result<String, String> {
    let path = base_dir.join(file);
    if path.is_dir() {
        return Err("is a folder, not a CSV file".into());
    }
    let bytes = std::fs::read(&path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format!("does not exist (looked for {})", path.display()),
        std::io::ErrorKind::PermissionDenied => "cannot be read: permission denied".into(),
        _ => format!("cannot be read ({e})"),
    })?;
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "is not a UTF-8 text file (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_numbered_as_in_the_file_and_fields_unquoted() {
        let text = "\u{feff}# source\n\n\"re\", cs \r\n1,2\n# note\n3,4\n";
        let lines: Vec<_> = content_lines(text).collect();
        assert_eq!(lines.iter().map(|(n, _)| *n).collect::<Vec<_>>(), [3, 4, 6]);
        assert_eq!(fields(lines[0].1), ["re", "cs"]);
        assert_eq!(fields(lines[2].1), ["3", "4"]);
    }
}
