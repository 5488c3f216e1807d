//! Whole lines to the host: semihosting traps to the debugger on every write, and `write!`
//! issues one write per formatted piece, so the board gathers each line in a fixed buffer and
//! hands it over in one call.

use core::fmt::{self, Write};

/// The longest line written in one piece, bytes (a state line is about 300); a longer line
/// goes out in several pieces.
pub const LINE: usize = 512;

/// A [`Write`] that forwards to `out` a line (or a full buffer) at a time.
pub struct Lines<W: Write> {
    out: W,
    line: heapless::String<LINE>,
}

impl<W: Write> Lines<W> {
    /// Buffers writes to `out`.
    pub fn new(out: W) -> Self {
        Self {
            out,
            line: heapless::String::new(),
        }
    }

    /// Writes what is buffered.
    pub fn flush(&mut self) -> fmt::Result {
        let result = self.out.write_str(&self.line);
        self.line.clear();
        result
    }
}

impl<W: Write> Write for Lines<W> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for piece in s.split_inclusive('\n') {
            if self.line.push_str(piece).is_err() {
                self.flush()?;
                if self.line.push_str(piece).is_err() {
                    self.out.write_str(piece)?;
                }
            }
            if piece.ends_with('\n') {
                self.flush()?;
            }
        }
        Ok(())
    }
}
