use super::*;

fn cat(name: &str) -> Category {
    Category::from_name(name).unwrap()
}

/// Parses `text` as `origin`, expecting an error; returns it with its message.
fn fails(text: &str) -> (ScaleError, String) {
    let err = ScaleDb::from_toml_str(text, "rooms/db.toml").unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("rooms/db.toml"),
        "message must name the file: {msg}"
    );
    (err, msg)
}

const CHAIR: &str = "[[category]]\nname = \"chair\"\nwidth = [0.25, 1.3]\nheight = [0.35, 1.5]\n";

#[test]
fn shipped_database_covers_all_80_categories() {
    let db = ScaleDb::shipped();
    assert_eq!(db.table().len(), Category::COUNT);
    assert_eq!(db.origin(), SHIPPED_ORIGIN);
    for c in Category::all() {
        let r = db.range(c).unwrap();
        r.validate(c.name()).unwrap();
        // Conservative but not absurd: the map uses these as neighbourhood radii.
        assert!(r.min_scale() >= 0.005, "{c}: minScale {}", r.min_scale());
        assert!(r.max_scale() <= 400.0, "{c}: maxScale {}", r.max_scale());
        assert!(
            r.width_m[0] > 0.0 && r.height_m[0] > 0.0,
            "{c}: zero minimum"
        );
    }
    assert_eq!(ScaleDb::default(), db);
}

#[test]
fn shipped_entries_each_have_a_rationale_line_naming_the_category() {
    let lines: Vec<&str> = SHIPPED_TOML.lines().collect();
    let mut seen = 0;
    for (i, line) in lines.iter().enumerate() {
        if *line != "[[category]]" {
            continue;
        }
        seen += 1;
        let name_line = lines[i + 1];
        let name = name_line
            .strip_prefix("name = \"")
            .and_then(|s| s.strip_suffix('"'))
            .unwrap_or_else(|| panic!("line {}: expected name = \"...\"", i + 2));
        let rationale = lines[i - 1];
        assert!(
            rationale.starts_with(&format!("# {name}: ")) && rationale.len() > name.len() + 20,
            "line {i}: entry {name:?} lacks a one-line rationale: {rationale:?}"
        );
    }
    assert_eq!(seen, Category::COUNT);
}

#[test]
fn shipped_horizontal_ranges_cover_narrowest_and_widest_footprints() {
    let db = ScaleDb::shipped();
    // (category, narrowest footprint, widest footprint), metres.
    for (name, narrow, wide) in [
        ("book", 0.015, 0.6), // a spine edge-on vs an open book
        ("couch", 0.8, 3.0),  // side-on depth vs a three-seater from the front
        ("bed", 0.9, 2.3),    // a single bed from its foot vs a bed side-on
        ("chair", 0.35, 1.0), // a chair side-on vs an armchair
        ("dining table", 0.6, 3.0),
        ("laptop", 0.2, 0.42),
        ("tv", 0.2, 2.0),
        ("refrigerator", 0.5, 0.95),
    ] {
        let r = db.range(cat(name)).unwrap();
        assert!(
            r.width_m[0] <= narrow && r.width_m[1] >= wide,
            "{name}: width {:?} must cover [{narrow}, {wide}]",
            r.width_m
        );
    }
    // A 5 m tall book is rejected (paper §3.2's example).
    let book = db.range(cat("book")).unwrap();
    assert!(!book.contains([0.2, 5.0]));
}

#[test]
fn parses_names_ids_integers_and_a_subset() {
    let text = "\
[[category]]
name = \"chair\"
width = [0.25, 1.3]
height = [0.35, 1.5]

[[category]]
id = 63
width = [1, 4]
height = [0.4, 1.3]
";
    let db = ScaleDb::from_toml_str(text, "two.toml").unwrap();
    assert_eq!(db.table().len(), 2);
    assert_eq!(db.origin(), "two.toml");
    let chair = db.range(cat("chair")).unwrap();
    assert_eq!((chair.width_m, chair.height_m), ([0.25, 1.3], [0.35, 1.5]));
    let couch = db.range(cat("couch")).unwrap();
    assert_eq!(couch.width_m, [1.0, 4.0]);
    // A bound of 0 and a degenerate range are accepted.
    let zero = "[[category]]\nname = \"cup\"\nwidth = [0, 0.2]\nheight = [0.1, 0.1]\n";
    assert!(ScaleDb::from_toml_str(zero, "z.toml").is_ok());
}

#[test]
fn lookup_of_a_missing_category_names_it_and_the_database() {
    let db = ScaleDb::from_toml_str(CHAIR, "only_chairs.toml").unwrap();
    let err = db.range(cat("couch")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ScaleError::NotInDatabase { category, .. } if category == cat("couch")));
    assert!(msg.contains("\"couch\"") && msg.contains("63"), "{msg}");
    assert!(msg.contains("only_chairs.toml"), "{msg}");
}

#[test]
fn unknown_category_name_and_ids() {
    let (err, msg) = fails(&CHAIR.replace("chair", "sofa"));
    assert!(
        matches!(err, ScaleError::UnknownCategory { ref entry, .. } if entry.index == 0 && entry.line == 1)
    );
    assert!(
        msg.contains("category[0]") && msg.contains("\"sofa\""),
        "{msg}"
    );
    for id in ["12", "0", "91", "-3", "4294967358"] {
        let text = CHAIR.replace("name = \"chair\"", &format!("id = {id}"));
        let (err, msg) = fails(&text);
        assert!(matches!(err, ScaleError::UnknownCategory { .. }), "{msg}");
        assert!(msg.contains(&format!("id {id}")), "{msg}");
    }
}

#[test]
fn both_or_neither_of_name_and_id() {
    let (err, msg) = fails(&CHAIR.replace("name = \"chair\"", "name = \"chair\"\nid = 62"));
    assert!(matches!(err, ScaleError::NameAndId { .. }), "{msg}");
    assert!(msg.contains("category[0] (\"chair\""), "{msg}");
    let (err, msg) = fails(&CHAIR.replace("name = \"chair\"\n", ""));
    assert!(
        matches!(
            err,
            ScaleError::MissingField {
                field: "name or id",
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("category[0] (line 1)"), "{msg}");
}

#[test]
fn duplicate_by_name_or_by_id_names_both_entries() {
    let text = format!("{CHAIR}\n{}", CHAIR.replace("name = \"chair\"", "id = 62"));
    let (err, msg) = fails(&text);
    match err {
        ScaleError::Duplicate {
            entry,
            first,
            category,
            ..
        } => {
            assert_eq!(category, cat("chair"));
            assert_eq!((first.index, entry.index), (0, 1));
            assert_eq!((first.line, entry.line), (1, 6));
        }
        other => panic!("expected Duplicate, got {other}"),
    }
    assert!(msg.contains("category[1] (id = 62, line 6)"), "{msg}");
    assert!(msg.contains("category[0] (\"chair\", line 1)"), "{msg}");
}

#[test]
fn min_above_max() {
    let (err, msg) = fails(&CHAIR.replace("[0.35, 1.5]", "[1.5, 0.35]"));
    assert!(
        matches!(err, ScaleError::MinAboveMax { field: "height", min, max, .. } if min == 1.5 && max == 0.35),
        "{msg}"
    );
    assert!(msg.contains("\"chair\""), "{msg}");
}

#[test]
fn negative_and_non_finite_bounds() {
    let (err, msg) = fails(&CHAIR.replace("[0.25, 1.3]", "[-0.25, 1.3]"));
    assert!(
        matches!(
            err,
            ScaleError::Negative {
                field: "width[0]",
                ..
            }
        ),
        "{msg}"
    );
    for bad in ["nan", "inf", "-inf", "+inf"] {
        let (err, msg) = fails(&CHAIR.replace("[0.35, 1.5]", &format!("[0.35, {bad}]")));
        assert!(
            matches!(
                err,
                ScaleError::NonFinite {
                    field: "height[1]",
                    ..
                }
            ),
            "{bad}: {msg}"
        );
        assert!(msg.contains("\"chair\""), "{msg}");
    }
}

#[test]
fn missing_width_or_height() {
    let (err, msg) = fails(&CHAIR.replace("width = [0.25, 1.3]\n", ""));
    assert!(
        matches!(err, ScaleError::MissingField { field: "width", .. }),
        "{msg}"
    );
    let (err, msg) = fails(&CHAIR.replace("height = [0.35, 1.5]\n", ""));
    assert!(
        matches!(
            err,
            ScaleError::MissingField {
                field: "height",
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("category[0] (\"chair\", line 1)"), "{msg}");
}

#[test]
fn wrong_types_and_shapes() {
    for (from, to, field) in [
        ("[0.25, 1.3]", "0.5", "width"),
        ("[0.25, 1.3]", "[0.25]", "width"),
        ("[0.25, 1.3]", "[0.25, 1.0, 1.3]", "width"),
        ("[0.35, 1.5]", "[\"0.35\", 1.5]", "height"),
        ("name = \"chair\"", "name = 62", "name"),
        ("name = \"chair\"", "id = \"62\"", "id"),
        ("name = \"chair\"", "id = 62.0", "id"),
    ] {
        let (err, msg) = fails(&CHAIR.replace(from, to));
        assert!(
            matches!(err, ScaleError::WrongType { field: f, .. } if f == field),
            "{to}: {msg}"
        );
        assert!(msg.contains("category[0]"), "{msg}");
    }
}

#[test]
fn unknown_fields_are_rejected() {
    let (err, msg) = fails(&CHAIR.replace("width", "widht"));
    assert!(
        matches!(err, ScaleError::UnknownField { ref field, .. } if field == "widht"),
        "{msg}"
    );
    assert!(msg.contains("\"chair\""), "{msg}");
    let (err, msg) = fails(&CHAIR.replace("[[category]]", "[[categories]]"));
    assert!(matches!(err, ScaleError::Toml { .. }), "{msg}");
    assert!(msg.contains("categories"), "{msg}");
}

#[test]
fn malformed_toml_gives_the_position() {
    let (err, msg) = fails(&format!(
        "{CHAIR}\n[[category]]\nname = \"cup\nwidth = [0.1, 0.2]\n"
    ));
    assert!(matches!(err, ScaleError::Toml { .. }), "{msg}");
    assert!(msg.contains("line 7"), "{msg}");
}

#[test]
fn empty_database_is_an_error() {
    let (err, _) = fails("# nothing here\n");
    assert!(matches!(err, ScaleError::Empty { .. }));
}

#[test]
fn entries_are_reported_by_index_and_line() {
    let text = format!(
        "# header\n\n{CHAIR}\n{}",
        CHAIR
            .replace("chair", "couch")
            .replace("[0.25, 1.3]", "[2, 1]")
    );
    let (err, msg) = fails(&text);
    match err {
        ScaleError::MinAboveMax { entry, field, .. } => {
            assert_eq!(field, "width");
            assert_eq!((entry.index, entry.line), (1, 8));
            assert_eq!(entry.key.as_deref(), Some("\"couch\""));
        }
        other => panic!("expected MinAboveMax, got {other}"),
    }
    assert!(msg.contains("category[1] (\"couch\", line 8)"), "{msg}");
}

#[test]
fn from_file_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.toml");
    std::fs::write(&path, CHAIR).unwrap();
    let db = ScaleDb::from_toml_file(&path).unwrap();
    assert_eq!(db.origin(), path.display().to_string());
    assert_eq!(db.table().len(), 1);

    std::fs::write(&path, CHAIR.replace("0.25", "-1")).unwrap();
    let msg = ScaleDb::from_toml_file(&path).unwrap_err().to_string();
    assert!(
        msg.contains(&path.display().to_string()) && msg.contains("\"chair\""),
        "{msg}"
    );

    let missing = dir.path().join("absent.toml");
    let err = ScaleDb::from_toml_file(&missing).unwrap_err();
    assert!(matches!(err, ScaleError::Io { .. }));
    assert!(err.to_string().contains("absent.toml"), "{err}");
}

#[test]
fn shipped_text_round_trips_through_the_parser() {
    // Every shipped range equals what its text says (no silent rounding or defaults).
    let db = ScaleDb::shipped();
    let chair = db.range(cat("chair")).unwrap();
    assert_eq!((chair.width_m, chair.height_m), ([0.25, 1.3], [0.35, 1.5]));
    let from_text = ScaleDb::from_toml_str(SHIPPED_TOML, SHIPPED_ORIGIN).unwrap();
    assert_eq!(from_text, db);
}
