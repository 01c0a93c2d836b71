//! Rendering shared by the commands: the JSON of a typed study result, and CSV.

use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;

use serde::Serialize;

/// Pretty-printed JSON of `x` with a trailing newline, keys in the order of its fields. A NaN
/// anywhere is an error ([`pumpgrind::num`]), so nothing half-valid is printed.
pub fn json<T: Serialize>(x: &T) -> anyhow::Result<String> {
    let mut s = serde_json::to_string_pretty(x)?;
    s.push('\n');
    Ok(s)
}

/// CSV text being written, `\n` after each record: a header, then records. A record is the
/// current *key* (see [`Csv::key`]), then values already formatted as they are to be printed,
/// quoted by the `csv` crate only where necessary (a comma, a quote or a line break; a quote
/// inside a quoted field is doubled), so a formatted number never is. The header is quoted only
/// where necessary too. Records of different lengths are an error.
pub struct Csv {
    /// Writes the values into `out`.
    w: csv::Writer<Shared>,
    /// The text so far (once `w` is flushed): the key goes in here directly.
    out: Shared,
    /// The key fields as written, each followed by the delimiter; empty for no key.
    key: Vec<u8>,
    /// The number of key fields, once a key is set: every key has as many.
    key_width: Option<usize>,
    /// The number of fields of a record [`Csv::numbers`] writes past `w`: key and values.
    width: Option<usize>,
    /// Whether `w` may hold a record not yet in `out`.
    pending: bool,
}

impl Csv {
    /// A CSV that starts with `header`.
    pub fn new<H>(header: H) -> anyhow::Result<Csv>
    where
        H: IntoIterator,
        H::Item: AsRef<[u8]>,
    {
        let mut head = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Necessary)
            .from_writer(Vec::new());
        head.write_record(header)?;
        let out = Shared::default();
        out.0
            .replace(head.into_inner().map_err(|e| e.into_error())?);
        let w = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Necessary)
            .from_writer(out.clone());
        Ok(Csv {
            w,
            out,
            key: Vec::new(),
            key_width: None,
            width: None,
            pending: false,
        })
    }

    /// The fields that start every following record: the names and labels beside the numbers
    /// of a trajectory or a figure's points, quoted unless they read as a number (the `csv`
    /// crate's `QuoteStyle::NonNumeric`). Encoded here once, not once per record.
    pub fn key<F: AsRef<str>>(
        &mut self,
        fields: impl IntoIterator<Item = F>,
    ) -> anyhow::Result<()> {
        let mut k = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::NonNumeric)
            .from_writer(Vec::new());
        let fields: Vec<F> = fields.into_iter().collect();
        let width = fields.len();
        if *self.key_width.get_or_insert(width) != width {
            anyhow::bail!("a CSV key of {width} fields after keys of another width");
        }
        self.key = if width == 0 {
            Vec::new()
        } else {
            // A whole record, so that the writer closes a quoted last field; its terminator
            // becomes the delimiter before the values.
            k.write_record(fields.iter().map(|f| f.as_ref()))?;
            let mut key = k.into_inner().map_err(|e| e.into_error())?;
            key.pop();
            key.push(b',');
            key
        };
        Ok(())
    }

    /// One record: the key, then `values`.
    pub fn record<F: AsRef<str>>(
        &mut self,
        values: impl IntoIterator<Item = F>,
    ) -> anyhow::Result<()> {
        if !self.key.is_empty() {
            // The writer holds no partial record here: its buffer goes out first, then the key.
            self.w.flush()?;
            self.out.0.borrow_mut().extend_from_slice(&self.key);
        }
        for field in values {
            self.w.write_field(field.as_ref())?;
        }
        self.pending = true;
        Ok(self.w.write_record(None::<&[u8]>)?)
    }

    /// One record of numbers: the key, then `values` each as `{:e}` (shortest round trip) or,
    /// with `digits`, `{:.digits$e}`. The same bytes as [`Csv::record`] of those strings,
    /// written straight into the text: such a number (digits, `.`, `e`, `-`, `inf`, `NaN`)
    /// never needs quoting, so the `csv` crate's scan of every byte of every field, which
    /// was most of the cost of a long trajectory, is skipped. Records of numbers must all
    /// have the same length too.
    pub fn numbers(&mut self, values: &[f64], digits: Option<usize>) -> anyhow::Result<()> {
        let width = self.key_width.unwrap_or(0) + values.len();
        if values.is_empty() || *self.width.get_or_insert(width) != width {
            anyhow::bail!("a CSV record of {width} fields after records of another length");
        }
        if self.pending {
            self.w.flush()?;
            self.pending = false;
        }
        let mut out = self.out.0.borrow_mut();
        out.extend_from_slice(&self.key);
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            match digits {
                None => write!(out, "{v:e}")?,
                Some(d) => write!(out, "{v:.d$e}")?,
            }
        }
        out.push(b'\n');
        Ok(())
    }

    /// The text.
    pub fn finish(mut self) -> anyhow::Result<String> {
        self.w.flush()?;
        Ok(String::from_utf8(self.out.0.take())?)
    }
}

/// The buffer a [`Csv`] writes into and adds its keys to, shared with its `csv::Writer`.
#[derive(Debug, Clone, Default)]
struct Shared(Rc<RefCell<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The CSV text of a table of formatted cells: `header`, then `rows` (see [`Csv`]; no key).
pub fn csv<H, R, F>(header: H, rows: R) -> anyhow::Result<String>
where
    H: IntoIterator,
    H::Item: AsRef<[u8]>,
    R: IntoIterator,
    R::Item: IntoIterator<Item = F>,
    F: AsRef<str>,
{
    let mut out = Csv::new(header)?;
    for r in rows {
        out.record(r)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table's quoting, by hand: the header and the cells are quoted only where a comma, a
    /// quote or a line break needs it; a ragged table is refused.
    #[test]
    fn table_quoting_by_hand() {
        let rows = vec![
            vec!["D=80 L=100", "1.5e-3", "inf", "say \"x\", y"],
            vec!["", "-2e0", "NaN", "≈20 s"],
        ];
        assert_eq!(
            csv(["a", "b", "c", "d"], &rows).unwrap(),
            "a,b,c,d\nD=80 L=100,1.5e-3,inf,\"say \"\"x\"\", y\"\n,-2e0,NaN,≈20 s\n"
        );
        assert_eq!(csv(["x, y"], [["1"]]).unwrap(), "\"x, y\"\n1\n");
        assert!(csv(["a"], vec![vec!["1"], vec!["1", "2"]]).is_err());
    }

    /// A key's quoting, by hand: a name is quoted, a number-like label not, an empty one is
    /// `""`, a quote inside is doubled; the values after it never are quoted.
    #[test]
    fn key_quoting_by_hand() {
        let mut out = Csv::new(["case", "series", "t", "y"]).unwrap();
        out.key(["D=80 L=100", "80"]).unwrap();
        out.record(["1.5e-3", "inf"]).unwrap();
        out.record(["-2e0", "NaN"]).unwrap();
        out.key(["", "say \"x\", y"]).unwrap();
        out.record(["0e0", "-inf"]).unwrap();
        assert_eq!(
            out.finish().unwrap(),
            "case,series,t,y\n\"D=80 L=100\",80,1.5e-3,inf\n\"D=80 L=100\",80,-2e0,NaN\n\
             \"\",\"say \"\"x\"\", y\",0e0,-inf\n"
        );
        // A key of another width, or a record of another length, is refused.
        let mut out = Csv::new(["k", "v"]).unwrap();
        out.key(["a"]).unwrap();
        assert!(out.key(["a", "b"]).is_err());
        out.record(["1"]).unwrap();
        assert!(out.record(["1", "2"]).is_err());
    }

    /// Keyed records are byte for byte what the `csv` crate writes with
    /// `QuoteStyle::NonNumeric` for whole records of the same names and formatted numbers
    /// (the writer this one replaced), over keys that are names, numbers, empty or need
    /// escaping and numbers of every kind, in both formats the commands use.
    #[test]
    fn keyed_equals_non_numeric() {
        let keys = [
            "D=80 L=100",
            "80",
            "-1.5",
            "",
            "a,b",
            "q\"x",
            "≈20 s",
            "inf",
            "nan",
            "line\nbreak",
        ];
        let numbers = [
            0.0,
            -0.0,
            1.5e-3,
            -2.0,
            7.0,
            1e300,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            123456.789,
        ];
        let mut ours = Csv::new(["k1", "k2", "x", "y"]).unwrap();
        let mut theirs = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::NonNumeric)
            .from_writer(b"k1,k2,x,y\n".to_vec());
        for (i, k1) in keys.iter().enumerate() {
            let k2 = keys[(3 * i + 1) % keys.len()];
            ours.key([k1, &k2]).unwrap();
            for (j, a) in numbers.iter().enumerate() {
                let b = numbers[(j * 7 + i) % numbers.len()];
                let cells = if (i + j) % 2 == 0 {
                    [format!("{a:e}"), format!("{b:e}")]
                } else {
                    [format!("{a:.6e}"), format!("{b:.6e}")]
                };
                ours.record(&cells).unwrap();
                theirs
                    .write_record([*k1, k2, &cells[0], &cells[1]])
                    .unwrap();
            }
        }
        let theirs = String::from_utf8(theirs.into_inner().unwrap()).unwrap();
        assert_eq!(ours.finish().unwrap(), theirs);
    }

    /// Records of numbers are byte for byte [`Csv::record`] of the same numbers formatted as
    /// strings, in both formats, with and without a key, over numbers of every kind; records
    /// of another length are refused.
    #[test]
    fn numbers_equal_formatted_records() {
        let numbers = [
            0.0,
            -0.0,
            1.5e-3,
            -2.0,
            1e300,
            -5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            123456.789,
        ];
        for keyed in [false, true] {
            for digits in [None, Some(6)] {
                let header = if keyed {
                    vec!["k", "x", "y"]
                } else {
                    vec!["x", "y"]
                };
                let mut direct = Csv::new(&header).unwrap();
                let mut strings = Csv::new(&header).unwrap();
                for (i, a) in numbers.iter().enumerate() {
                    if keyed && i % 4 == 0 {
                        let k = ["D=80 L=100", "a,b", "", "80"][i / 4];
                        direct.key([k]).unwrap();
                        strings.key([k]).unwrap();
                    }
                    let b = numbers[(i * 3 + 1) % numbers.len()];
                    direct.numbers(&[*a, b], digits).unwrap();
                    let f = |v: f64| match digits {
                        None => format!("{v:e}"),
                        Some(d) => format!("{v:.d$e}"),
                    };
                    strings.record([f(*a), f(b)]).unwrap();
                }
                assert_eq!(direct.finish().unwrap(), strings.finish().unwrap());
            }
        }
        // After a record through the csv writer the numbers follow it, in order.
        let mut mixed = Csv::new(["x", "y"]).unwrap();
        mixed.record(["a,b", "1"]).unwrap();
        mixed.numbers(&[2.0, 3.5], None).unwrap();
        assert_eq!(mixed.finish().unwrap(), "x,y\n\"a,b\",1\n2e0,3.5e0\n");
        let mut ragged = Csv::new(["x", "y"]).unwrap();
        ragged.numbers(&[1.0, 2.0], None).unwrap();
        assert!(ragged.numbers(&[1.0], None).is_err());
        assert!(ragged.numbers(&[], None).is_err());
    }
}
