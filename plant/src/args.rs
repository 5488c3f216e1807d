//! Command-line value parsers shared by the `plant` and `harness` commands.

/// An on/off switch (`--hill on|off`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

impl Switch {
    /// Whether the switch is on.
    pub fn is_on(self) -> bool {
        self == Self::On
    }
}

/// Parses `K` comma-separated finite numbers, such as `0.1,0.12`.
pub fn parse_list<const K: usize>(text: &str) -> Result<[f64; K], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            let x: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("`{}` is not a number", v.trim()))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("`{}` is not finite", v.trim()))
            }
        })
        .collect::<Result<_, _>>()?;
    values
        .try_into()
        .map_err(|v: Vec<f64>| format!("expected {K} comma-separated numbers, got {}", v.len()))
}

#[cfg(test)]
mod tests {
    use super::parse_list;

    #[test]
    fn lists_parse_and_reject() {
        assert_eq!(parse_list::<2>(" 0.1, -2e-3"), Ok([0.1, -2e-3]));
        assert!(parse_list::<2>("1").unwrap_err().contains("expected 2"));
        assert!(parse_list::<2>("1,nan").unwrap_err().contains("not finite"));
        assert!(parse_list::<2>("1,x").unwrap_err().contains("not a number"));
    }
}
