//! The VTK XML documents: `UnstructuredGrid` (`.vtu`, ASCII, Float64) and `Collection` (`.pvd`),
//! after the file-format description of VTK ("VTK File Formats", XML formats).

use std::fmt::Write as _;

use nalgebra::Vector3;

use super::ribbon::{Ribbon, RibbonState};

/// VTK cell type of a two-point line.
pub const VTK_LINE: u8 = 3;
/// VTK cell type of a four-point quadrilateral.
pub const VTK_QUAD: u8 = 9;

/// Numbers of one field-data array of a file (the data set's `FieldData`), e.g. `TimeValue`.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldValue {
    /// Array name.
    pub name: String,
    /// Its values (one tuple of that many components).
    pub values: Vec<f64>,
}

impl FieldValue {
    /// A field of one or more numbers.
    pub fn new(name: impl Into<String>, values: &[f64]) -> Self {
        Self {
            name: name.into(),
            values: values.to_vec(),
        }
    }
}

/// Lossless text of a number: the shortest form that parses back to the same `f64`, plain in
/// [1e-4, 1e15), with an exponent otherwise.
fn number(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Escape the characters XML reserves in an attribute value.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One `DataArray` element: `values` are the rows, `components` per row.
fn data_array(
    out: &mut String,
    indent: &str,
    kind: &str,
    name: Option<&str>,
    components: usize,
    rows: impl Iterator<Item = String>,
) {
    let _ = write!(out, "{indent}<DataArray type=\"{kind}\"");
    if let Some(n) = name {
        let _ = write!(out, " Name=\"{}\"", escape(n));
    }
    let _ = writeln!(
        out,
        " NumberOfComponents=\"{components}\" format=\"ascii\">"
    );
    for row in rows {
        let _ = writeln!(out, "{indent}  {row}");
    }
    let _ = writeln!(out, "{indent}</DataArray>");
}

fn vector_rows(v: &[Vector3<f64>]) -> impl Iterator<Item = String> + '_ {
    v.iter()
        .map(|p| format!("{} {} {}", number(p[0]), number(p[1]), number(p[2])))
}

/// The document around a piece: header, field data, then `piece`'s body.
fn grid_document(
    ribbon: &Ribbon,
    points: &[Vector3<f64>],
    body: &Body,
    field: &[FieldValue],
) -> String {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n",
    );
    out.push_str("  <UnstructuredGrid>\n");
    if !field.is_empty() {
        out.push_str("    <FieldData>\n");
        for f in field {
            let _ = writeln!(
                out,
                "      <DataArray type=\"Float64\" Name=\"{}\" NumberOfTuples=\"1\" \
                 NumberOfComponents=\"{}\" format=\"ascii\">",
                escape(&f.name),
                f.values.len()
            );
            let row: Vec<String> = f.values.iter().map(|&v| number(v)).collect();
            let _ = writeln!(out, "        {}", row.join(" "));
            out.push_str("      </DataArray>\n");
        }
        out.push_str("    </FieldData>\n");
    }
    let _ = writeln!(
        out,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        ribbon.cells.len()
    );
    let ind = "        ";
    match body.point_vectors.first() {
        Some((first, _)) => {
            let _ = writeln!(out, "      <PointData Vectors=\"{}\">", escape(first));
        }
        None => out.push_str("      <PointData>\n"),
    }
    for (name, v) in &body.point_vectors {
        data_array(&mut out, ind, "Float64", Some(name), 3, vector_rows(v));
    }
    data_array(
        &mut out,
        ind,
        "Int32",
        Some("member"),
        1,
        ribbon.members.iter().map(|m| m.to_string()),
    );
    data_array(
        &mut out,
        ind,
        "Int32",
        Some("node"),
        1,
        ribbon.nodes.iter().map(|j| j.to_string()),
    );
    out.push_str("      </PointData>\n");
    out.push_str("      <CellData>\n");
    for (name, v) in &body.cell_vectors {
        data_array(&mut out, ind, "Float64", Some(name), 3, vector_rows(v));
    }
    let cells = &ribbon.cells;
    data_array(
        &mut out,
        ind,
        "Int32",
        Some("member"),
        1,
        cells.iter().map(|c| c.member.to_string()),
    );
    data_array(
        &mut out,
        ind,
        "Int32",
        Some("element"),
        1,
        cells.iter().map(|c| c.element.to_string()),
    );
    data_array(
        &mut out,
        ind,
        "Float64",
        Some("chord_m"),
        1,
        cells.iter().map(|c| number(c.width)),
    );
    out.push_str("      </CellData>\n");
    out.push_str("      <Points>\n");
    data_array(&mut out, ind, "Float64", None, 3, vector_rows(points));
    out.push_str("      </Points>\n");
    out.push_str("      <Cells>\n");
    data_array(
        &mut out,
        ind,
        "Int64",
        Some("connectivity"),
        1,
        cells.iter().map(|c| {
            let ids: Vec<String> = c.points.iter().map(|p| p.to_string()).collect();
            ids.join(" ")
        }),
    );
    let mut end = 0;
    data_array(
        &mut out,
        ind,
        "Int64",
        Some("offsets"),
        1,
        cells.iter().map(|c| {
            end += c.points.len();
            end.to_string()
        }),
    );
    data_array(
        &mut out,
        ind,
        "UInt8",
        Some("types"),
        1,
        cells.iter().map(|c| c.kind.to_string()),
    );
    out.push_str("      </Cells>\n");
    out.push_str("    </Piece>\n");
    out.push_str("  </UnstructuredGrid>\n");
    out.push_str("</VTKFile>\n");
    out
}

/// Named point and cell vectors of a piece.
struct Body<'a> {
    point_vectors: Vec<(&'a str, &'a [Vector3<f64>])>,
    cell_vectors: Vec<(&'a str, &'a [Vector3<f64>])>,
}

/// The `.vtu` document of the ribbon at `state`: the deformed points, point data
/// `displacement` (the active vectors, for Warp By Vector), `rotation`, then `extra` (e.g. mode
/// shapes, one vector per point), `member` and `node`; cell data `force_B`, `moment_B`,
/// `member`, `element`, `chord_m`; `field` as the data set's field data (e.g. `TimeValue`).
pub fn unstructured_grid(
    ribbon: &Ribbon,
    state: &RibbonState,
    extra: &[(&str, &[Vector3<f64>])],
    field: &[FieldValue],
) -> String {
    let mut point_vectors: Vec<(&str, &[Vector3<f64>])> = vec![
        ("displacement", &state.displacement),
        ("rotation", &state.rotation),
    ];
    point_vectors.extend_from_slice(extra);
    let body = Body {
        point_vectors,
        cell_vectors: vec![("force_B", &state.force), ("moment_B", &state.moment)],
    };
    grid_document(ribbon, &state.points, &body, field)
}

/// The `.vtu` document of the undeformed ribbon (same points, cells and order as every state's
/// document), with point data `member`, `node` and cell data `member`, `element`, `chord_m`.
pub fn reference_grid(ribbon: &Ribbon) -> String {
    let body = Body {
        point_vectors: Vec::new(),
        cell_vectors: Vec::new(),
    };
    grid_document(ribbon, &ribbon.points, &body, &[])
}

/// The `.pvd` collection of `(time, file name)` entries, in the order given.
pub fn collection(entries: &[(f64, String)]) -> String {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    out.push_str("  <Collection>\n");
    for (t, file) in entries {
        let _ = writeln!(
            out,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            number(*t),
            escape(file)
        );
    }
    out.push_str("  </Collection>\n");
    out.push_str("</VTKFile>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_names_are_escaped() {
        for v in [0.0, -0.0, 1.0 / 3.0, 1e-20, -2.5e17, 123456.789, 1e-4] {
            assert_eq!(number(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
        assert_eq!(number(1e-20), "1e-20");
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        let pvd = collection(&[(0.0, "a.vtu".into()), (0.5, "b&c.vtu".into())]);
        assert!(pvd.contains("timestep=\"0.5\" group=\"\" part=\"0\" file=\"b&amp;c.vtu\""));
    }
}
