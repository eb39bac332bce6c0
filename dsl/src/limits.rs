//! The limits a script runs within: those its Rhai engine enforces and those of
//! what a run may keep in memory.

/// Default `Options::max_operations`: some seconds of Rhai, far above what a
/// scenario's own logic takes. The simulations run in Rust and count as one operation,
/// so only a runaway loop reaches it.
pub const MAX_OPERATIONS: u64 = 50_000_000;

/// Function calls may nest this deep (a runaway recursion stops here).
pub const MAX_CALL_LEVELS: usize = 64;
/// The largest string a script may build, in bytes.
pub const MAX_STRING: usize = 1 << 20;
/// The largest array: a run's series of a million rows still fits.
pub const MAX_ARRAY: usize = 1 << 22;
/// The most map fields in one value. Rhai counts the fields of every map inside a
/// value together, so this bounds an array of maps too. It is as many as array items.
pub const MAX_MAP: usize = MAX_ARRAY;
/// The most values one set of rows (`grid`, the sampling designs, a sweep's) holds:
/// rows × fields, and the items of the arrays and maps in its fields. Rhai's size
/// limits do not see inside rows, so they count themselves. Some 16 fields of a
/// million rows.
pub const MAX_ROWS_CELLS: usize = 1 << 24;
/// The most values all the rows alive in a process hold together. Rhai counts a set
/// of rows as one value, so an array or a map of them would escape
/// [`MAX_ROWS_CELLS`] without it.
pub const MAX_LIVE_ROWS_CELLS: usize = 4 * MAX_ROWS_CELLS;
/// The most numbers one run may keep in memory (rows × (recorded variables + time)):
/// 256 MiB of them, some 3 million rows of 10 variables; a run that would record more
/// is refused before it starts.
pub const MAX_RUN_VALUES: usize = 1 << 25;

/// What the limits were, for the messages that say a script reached one.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_operations: u64,
    pub max_call_levels: usize,
}

impl Limits {
    /// The limits of an engine that may take `max_operations`.
    pub fn new(max_operations: u64) -> Limits {
        Limits {
            max_operations,
            max_call_levels: MAX_CALL_LEVELS,
        }
    }
}
