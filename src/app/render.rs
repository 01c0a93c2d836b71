//! Rendering shared by the commands: the JSON of a typed study result, and CSV.

use serde::Serialize;

/// Pretty-printed JSON of `x` with a trailing newline, keys in the order of its fields. A NaN
/// anywhere is an error ([`pumpgrind::num`]), so nothing half-valid is printed.
pub fn json<T: Serialize>(x: &T) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(x)?;
    s.push('\n');
    Ok(s)
}

/// How the fields of a CSV's rows are quoted (by the `csv` crate; a quote inside a quoted
/// field is doubled). The header row is quoted only where necessary in either case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quote {
    /// A field holding a comma, a quote or a line break: the tables of formatted cells.
    Necessary,
    /// Every field that does not read as a number: the names and labels beside the numbers
    /// of a trajectory or a figure's points.
    NonNumeric,
}

/// CSV text being written, `\n` after each record: a header, then records of fields already
/// formatted as they are to be printed. Records of different lengths are an error.
pub struct Csv {
    w: csv::Writer<Vec<u8>>,
}

impl Csv {
    /// A CSV that starts with `header`, its records quoted as `quote` says.
    pub fn new<H>(header: H, quote: Quote) -> anyhow::Result<Csv>
    where
        H: IntoIterator,
        H::Item: AsRef<[u8]>,
    {
        let mut head = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Necessary)
            .from_writer(Vec::new());
        head.write_record(header)?;
        let buf = head.into_inner().map_err(|e| e.into_error())?;
        let style = match quote {
            Quote::Necessary => csv::QuoteStyle::Necessary,
            Quote::NonNumeric => csv::QuoteStyle::NonNumeric,
        };
        let w = csv::WriterBuilder::new()
            .quote_style(style)
            .from_writer(buf);
        Ok(Csv { w })
    }

    /// One record.
    pub fn record<F: AsRef<str>>(
        &mut self,
        fields: impl IntoIterator<Item = F>,
    ) -> anyhow::Result<()> {
        for field in fields {
            self.w.write_field(field.as_ref())?;
        }
        Ok(self.w.write_record(None::<&[u8]>)?)
    }

    /// The text.
    pub fn finish(self) -> anyhow::Result<String> {
        let bytes = self.w.into_inner().map_err(|e| e.into_error())?;
        Ok(String::from_utf8(bytes)?)
    }
}

/// The CSV text of a table: `header`, then `rows` (see [`Csv`]).
pub fn csv<H, R, F>(header: H, rows: R, quote: Quote) -> anyhow::Result<String>
where
    H: IntoIterator,
    H::Item: AsRef<[u8]>,
    R: IntoIterator,
    R::Item: IntoIterator<Item = F>,
    F: AsRef<str>,
{
    let mut out = Csv::new(header, quote)?;
    for r in rows {
        out.record(r)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quoting of both styles, by hand: the header is never quoted without need, a
    /// number never, a name always in `NonNumeric`, and a comma or quote in either.
    #[test]
    fn quoting_by_hand() {
        let rows = vec![
            vec!["D=80 L=100", "1.5e-3", "inf", "say \"x\", y"],
            vec!["", "-2e0", "NaN", "≈20 s"],
        ];
        assert_eq!(
            csv(&["case", "t", "y", "u"], &rows, Quote::NonNumeric).unwrap(),
            "case,t,y,u\n\"D=80 L=100\",1.5e-3,inf,\"say \"\"x\"\", y\"\n\"\",-2e0,NaN,\"≈20 s\"\n"
        );
        assert_eq!(
            csv(&["a", "b", "c", "d"], &rows, Quote::Necessary).unwrap(),
            "a,b,c,d\nD=80 L=100,1.5e-3,inf,\"say \"\"x\"\", y\"\n,-2e0,NaN,≈20 s\n"
        );
        // A header cell with a comma is quoted; a ragged table is refused.
        assert_eq!(
            csv(&["x, y"], [["1"]], Quote::Necessary).unwrap(),
            "\"x, y\"\n1\n"
        );
        assert!(csv(&["a"], vec![vec!["1"], vec!["1", "2"]], Quote::Necessary).is_err());
    }
}
