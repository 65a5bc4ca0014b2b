//! Reading the Markdown tables of a report.

/// The body rows of the first Markdown table whose header line starts with `head`, each split
/// into its trimmed cells (the empty cells outside the outer bars dropped). Panics, naming
/// `head`, when the report has no such table.
pub fn table(report: &str, head: &str) -> Vec<Vec<String>> {
    let lines: Vec<&str> = report.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with(head))
        .unwrap_or_else(|| panic!("no table {head:?} in the report"));
    lines[start + 2..]
        .iter()
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<String> = l.split('|').map(|c| c.trim().to_string()).collect();
            cells[1..cells.len() - 1].to_vec()
        })
        .collect()
}
