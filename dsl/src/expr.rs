//! Signals and conditions in scripts: `signal("car.v") >= 27.8`,
//! `signal("car.s") - 22.2 * time() > 12 & time() < 5`. They are data
//! ([`runner::sim::Expr`], [`runner::sim::Condition`]) that the master tests at every
//! step (events) or that a run's results are searched with (`run.first(...)`); the
//! script only builds them.
//!
//! Each operator refuses, where it is built, a signal or condition beyond the bounds
//! the master compiles ([`MAX_DEPTH`], [`MAX_NODES`], [`MAX_COMPARISONS`]). So no loop
//! in a script can grow one without bound. What it builds is cheap to copy
//! (subexpressions are shared), so the operation limit sees the work.

use rhai::{Dynamic, Engine};
use runner::sim::condition::{MAX_COMPARISONS, MAX_DEPTH, MAX_NODES};
use runner::sim::{Cmp, Expr, Op};

use crate::call::{fail, number, RhaiResultOf};

/// An expression with its size (the script's `Signal`).
#[derive(Debug, Clone)]
pub struct Signal {
    pub expr: Expr,
    /// Operands and operators.
    nodes: usize,
    /// Nesting levels (a leaf is 1).
    depth: usize,
}

/// A condition with its size (the script's `Condition`).
#[derive(Debug, Clone)]
pub struct Condition {
    pub condition: runner::sim::Condition,
    comparisons: usize,
    /// `&`/`|` nesting levels (a comparison is 1).
    depth: usize,
}

impl Signal {
    fn leaf(expr: Expr) -> Signal {
        Signal {
            expr,
            nodes: 1,
            depth: 1,
        }
    }

    fn constant(v: &Dynamic, what: &str) -> RhaiResultOf<Signal> {
        Ok(Signal::leaf(Expr::Const(number(v, what)?)))
    }

    fn checked(expr: Expr, nodes: usize, depth: usize) -> RhaiResultOf<Signal> {
        if depth > MAX_DEPTH {
            return Err(fail(format!(
                "the signal would nest more than {MAX_DEPTH} levels deep: build conditions from a few operations on signals"
            )));
        }
        if nodes > MAX_NODES {
            return Err(fail(format!(
                "the signal would have more than {MAX_NODES} operands and operators: build conditions from a few operations on signals"
            )));
        }
        Ok(Signal { expr, nodes, depth })
    }

    fn unary(self, make: fn(Expr) -> Expr) -> RhaiResultOf<Signal> {
        Signal::checked(make(self.expr), self.nodes + 1, self.depth + 1)
    }

    fn binary(op: Op, a: Signal, b: Signal) -> RhaiResultOf<Signal> {
        Signal::checked(
            Expr::binary(op, a.expr, b.expr),
            a.nodes + b.nodes + 1,
            a.depth.max(b.depth) + 1,
        )
    }

    fn compare(self, cmp: Cmp, other: Signal) -> Condition {
        Condition {
            condition: self.expr.compare(cmp, other.expr),
            comparisons: 1,
            depth: 1,
        }
    }
}

impl Condition {
    /// `a & b` (`all`) or `a | b`: flattened as [`runner::sim::Condition`] does, so a
    /// chain of one kind stays one level.
    fn combine(a: Condition, b: Condition, all: bool) -> RhaiResultOf<Condition> {
        use runner::sim::Condition as C;
        let inner = |c: &Condition| match (&c.condition, all) {
            (C::All(_), true) | (C::Any(_), false) => c.depth - 1,
            _ => c.depth,
        };
        let depth = inner(&a).max(inner(&b)) + 1;
        let comparisons = a.comparisons + b.comparisons;
        if depth > MAX_DEPTH {
            return Err(fail(format!(
                "the condition would nest & and | more than {MAX_DEPTH} levels deep"
            )));
        }
        if comparisons > MAX_COMPARISONS {
            return Err(fail(format!(
                "the condition would combine more than {MAX_COMPARISONS} comparisons"
            )));
        }
        let condition = if all {
            a.condition.and(b.condition)
        } else {
            a.condition.or(b.condition)
        };
        Ok(Condition {
            condition,
            comparisons,
            depth,
        })
    }
}

fn arith(engine: &mut Engine, symbol: &str, op: Op) {
    engine.register_fn(symbol, move |a: Signal, b: Signal| Signal::binary(op, a, b));
    engine.register_fn(
        symbol,
        move |a: Signal, b: Dynamic| -> RhaiResultOf<Signal> {
            Signal::binary(op, a, Signal::constant(&b, "the other operand")?)
        },
    );
    engine.register_fn(
        symbol,
        move |a: Dynamic, b: Signal| -> RhaiResultOf<Signal> {
            Signal::binary(op, Signal::constant(&a, "the other operand")?, b)
        },
    );
}

fn compare(engine: &mut Engine, symbol: &str, cmp: Cmp) {
    engine.register_fn(symbol, move |a: Signal, b: Signal| a.compare(cmp, b));
    engine.register_fn(
        symbol,
        move |a: Signal, b: Dynamic| -> RhaiResultOf<Condition> {
            Ok(a.compare(cmp, Signal::constant(&b, "the value compared")?))
        },
    );
    engine.register_fn(
        symbol,
        move |a: Dynamic, b: Signal| -> RhaiResultOf<Condition> {
            Ok(Signal::constant(&a, "the value compared")?.compare(cmp, b))
        },
    );
}

/// Registers `signal`, `time`, the arithmetic and comparison operators on signals,
/// `&` and `|` on conditions, `abs`, and their text forms.
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<Signal>("Signal")
        .register_type_with_name::<Condition>("Condition")
        .register_fn("signal", |name: &str| Signal::leaf(Expr::var(name)))
        .register_fn("time", || Signal::leaf(Expr::Time))
        .register_fn("-", |a: Signal| a.unary(|e| -e))
        .register_fn("abs", |a: Signal| a.unary(Expr::abs))
        .register_fn("&", |a: Condition, b: Condition| {
            Condition::combine(a, b, true)
        })
        .register_fn("|", |a: Condition, b: Condition| {
            Condition::combine(a, b, false)
        })
        .register_fn("to_string", |e: &mut Signal| e.expr.to_string())
        .register_fn("to_debug", |e: &mut Signal| format!("signal({})", e.expr))
        .register_fn("to_string", |c: &mut Condition| c.condition.to_string())
        .register_fn("to_debug", |c: &mut Condition| {
            format!("condition({})", c.condition)
        });
    for (s, op) in [
        ("+", Op::Add),
        ("-", Op::Sub),
        ("*", Op::Mul),
        ("/", Op::Div),
    ] {
        arith(engine, s, op);
    }
    for (s, cmp) in [
        ("<", Cmp::Lt),
        ("<=", Cmp::Le),
        (">", Cmp::Gt),
        (">=", Cmp::Ge),
    ] {
        compare(engine, s, cmp);
    }
}
