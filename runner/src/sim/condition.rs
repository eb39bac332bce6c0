//! Conditions on a run's variables and time, e.g. `car.v >= 27.8` or
//! `s - 22.2 * time < 12`. The master tests them at every communication point
//! ([`super::events`]), and results are searched for them afterwards.
//!
//! A [`Condition`] names its variables. [`Condition::compile`] resolves each name once (to a
//! buffer slot in the master, to a column in a result table). It compiles each comparison
//! into the shape it is tested in. A variable or the time against a constant (the usual
//! condition) is a load and a compare; other expressions become short postfix programs.
//! Testing a condition at a step is a few loads and arithmetic operations, with no
//! allocation and no name lookup.
//!
//! Besides whether it holds, a condition has a *margin*: a continuous number that is
//! non-negative exactly where it holds (`a >= b`: `a − b`; `a <= b`: `b − a`; all of
//! several: the least margin; any of several: the greatest). Where a condition starts to hold
//! between two communication points, linear interpolation of the margin locates the crossing
//! ([`crossing_time`]). That is exact for signals linear over the step, and within O(h²) of
//! the true crossing for smooth ones. A condition on held variables only (Integer, Boolean,
//! discrete Real: [`Leaf::held`]) and not on time jumps rather than crosses. It is found at
//! the communication point where it holds ([`Test::crossing`]).
//!
//! Sizes are bounded ([`MAX_DEPTH`], [`MAX_NODES`], [`MAX_COMPARISONS`]): a larger
//! condition is refused when compiled, and the scenario language refuses it while it
//! is built. Subexpressions are shared (`Arc`), so copying an expression is cheap.

use std::fmt;
use std::sync::Arc;

use crate::error::{Error, Result};

/// How deeply an expression, and separately a condition's `&`/`|` combination, may
/// nest (no script writes more; the bound keeps every recursion over them short and
/// evaluation on a fixed-size stack).
pub const MAX_DEPTH: usize = 32;
/// The most operands and operators one expression may have.
pub const MAX_NODES: usize = 256;
/// The most comparisons one condition may combine.
pub const MAX_COMPARISONS: usize = 16;

/// An arithmetic expression over variables (by name), the time and constants.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Const(f64),
    /// The communication point.
    Time,
    /// A variable, `instance.variable` (or the plain name in a system of one).
    Var(Arc<str>),
    Neg(Arc<Expr>),
    Abs(Arc<Expr>),
    Binary(Op, Arc<Expr>, Arc<Expr>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

/// A comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    Lt,
    Le,
    Gt,
    Ge,
}

/// A condition: comparisons of expressions, combined.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    Compare(Expr, Cmp, Expr),
    /// Holds where all of them hold.
    All(Vec<Condition>),
    /// Holds where any of them holds.
    Any(Vec<Condition>),
}

impl std::ops::Neg for Expr {
    type Output = Expr;

    fn neg(self) -> Expr {
        Expr::Neg(Arc::new(self))
    }
}

impl Expr {
    pub fn var(name: &str) -> Expr {
        Expr::Var(name.into())
    }

    pub fn binary(op: Op, a: Expr, b: Expr) -> Expr {
        Expr::Binary(op, Arc::new(a), Arc::new(b))
    }

    pub fn abs(a: Expr) -> Expr {
        Expr::Abs(Arc::new(a))
    }

    pub fn compare(self, cmp: Cmp, other: Expr) -> Condition {
        Condition::Compare(self, cmp, other)
    }

    /// The variable names, in order of appearance (with repeats).
    fn names<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Expr::Const(_) | Expr::Time => {}
            Expr::Var(n) => out.push(n),
            Expr::Neg(e) | Expr::Abs(e) => e.names(out),
            Expr::Binary(_, a, b) => {
                a.names(out);
                b.names(out);
            }
        }
    }
}

impl Condition {
    /// `self && other`, flattening nested conjunctions.
    pub fn and(self, other: Condition) -> Condition {
        match (self, other) {
            (Condition::All(mut a), Condition::All(b)) => {
                a.extend(b);
                Condition::All(a)
            }
            (Condition::All(mut a), c) => {
                a.push(c);
                Condition::All(a)
            }
            (c, Condition::All(mut b)) => {
                b.insert(0, c);
                Condition::All(b)
            }
            (a, b) => Condition::All(vec![a, b]),
        }
    }

    /// `self || other`, flattening nested disjunctions.
    pub fn or(self, other: Condition) -> Condition {
        match (self, other) {
            (Condition::Any(mut a), Condition::Any(b)) => {
                a.extend(b);
                Condition::Any(a)
            }
            (Condition::Any(mut a), c) => {
                a.push(c);
                Condition::Any(a)
            }
            (c, Condition::Any(mut b)) => {
                b.insert(0, c);
                Condition::Any(b)
            }
            (a, b) => Condition::Any(vec![a, b]),
        }
    }

    /// Every variable name the condition uses, each once, in order of appearance.
    pub fn variables(&self) -> Vec<&str> {
        let mut all = Vec::new();
        self.collect(&mut all);
        let mut seen = Vec::new();
        for n in all {
            if !seen.contains(&n) {
                seen.push(n);
            }
        }
        seen
    }

    fn collect<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Condition::Compare(a, _, b) => {
                a.names(out);
                b.names(out);
            }
            Condition::All(cs) | Condition::Any(cs) => cs.iter().for_each(|c| c.collect(out)),
        }
    }

    /// Resolves every variable with `resolve` (called once per distinct name) and
    /// compiles the expressions. Refuses a condition larger than the bounds of this
    /// module.
    pub fn compile<L: Copy>(
        &self,
        resolve: &mut impl FnMut(&str) -> Result<Leaf<L>>,
    ) -> Result<Test<L>> {
        let mut c = Compiler {
            resolve,
            leaves: Vec::new(),
            continuous: false,
            comparisons: 0,
            code: Vec::new(),
        };
        let node = c.condition(self, 0)?;
        Ok(Test {
            node,
            code: c.code,
            jumps: !c.continuous,
        })
    }
}

/// What a variable of a condition resolves to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf<L> {
    /// Where its value is read.
    pub at: L,
    /// It holds its value between communication points (an Integer, a Boolean, a
    /// discrete Real: see [`crate::input::Interpolation::of`]), so it jumps rather than
    /// crosses a level.
    pub held: bool,
}

/// The state of one compilation: the names resolved so far, whether anything
/// continuous (time, a continuous variable) is read, and the test being built.
struct Compiler<'r, L, R> {
    resolve: &'r mut R,
    leaves: Vec<(Arc<str>, Leaf<L>)>,
    continuous: bool,
    comparisons: usize,
    code: Vec<Instr<L>>,
}

fn too_deep() -> Error {
    Error::Setup(format!(
        "the condition is nested too deeply (more than {MAX_DEPTH} levels)"
    ))
}

impl<L: Copy, R: FnMut(&str) -> Result<Leaf<L>>> Compiler<'_, L, R> {
    fn condition(&mut self, c: &Condition, level: usize) -> Result<Node<L>> {
        if level >= MAX_DEPTH {
            return Err(too_deep());
        }
        Ok(match c {
            Condition::Compare(a, cmp, b) => {
                self.comparisons += 1;
                if self.comparisons > MAX_COMPARISONS {
                    return Err(Error::Setup(format!(
                        "the condition combines more than {MAX_COMPARISONS} comparisons"
                    )));
                }
                let (lhs, rhs) = (self.operand(a)?, self.operand(b)?);
                Node::Compare(Comparison::of(lhs, *cmp, rhs))
            }
            Condition::All(cs) | Condition::Any(cs) => {
                if cs.is_empty() {
                    return Err(Error::Setup(
                        "a combined condition needs at least one condition".into(),
                    ));
                }
                let parts = cs
                    .iter()
                    .map(|c| self.condition(c, level + 1))
                    .collect::<Result<Vec<_>>>()?;
                if matches!(c, Condition::All(_)) {
                    Node::All(parts)
                } else {
                    Node::Any(parts)
                }
            }
        })
    }

    fn leaf(&mut self, name: &Arc<str>) -> Result<Leaf<L>> {
        if let Some(&(_, leaf)) = self.leaves.iter().find(|(n, _)| n == name) {
            return Ok(leaf);
        }
        let leaf = (self.resolve)(name)?;
        self.leaves.push((name.clone(), leaf));
        Ok(leaf)
    }

    fn operand(&mut self, e: &Expr) -> Result<Operand<L>> {
        let start = self.code.len();
        let mut code = Vec::new();
        let depth = self.emit(e, &mut code, 0, 0)?;
        Ok(match code.as_slice() {
            [Instr::Const(v)] => Operand::Const(*v),
            [Instr::Time] => Operand::Time,
            [Instr::Load(leaf)] => Operand::Load(*leaf),
            _ => {
                self.code.extend(code);
                // Both fit in a u16.
                let () = CODE_FITS;
                Operand::Ops {
                    start: start as u16,
                    end: self.code.len() as u16,
                    shallow: depth <= SHALLOW,
                }
            }
        })
    }

    /// Emits `e` at recursion level `level` onto a stack `depth` deep; returns the
    /// stack depth it needs. The stack is never deeper than the recursion, so the
    /// level bound is the stack bound too.
    fn emit(
        &mut self,
        e: &Expr,
        code: &mut Vec<Instr<L>>,
        level: usize,
        depth: usize,
    ) -> Result<usize> {
        if level >= MAX_DEPTH {
            return Err(Error::Setup(format!(
                "the expression is nested too deeply (more than {MAX_DEPTH} levels)"
            )));
        }
        if code.len() >= MAX_NODES {
            return Err(Error::Setup(format!(
                "the expression has more than {MAX_NODES} operands and operators"
            )));
        }
        Ok(match e {
            Expr::Const(v) => {
                code.push(Instr::Const(*v));
                depth + 1
            }
            Expr::Time => {
                self.continuous = true;
                code.push(Instr::Time);
                depth + 1
            }
            Expr::Var(name) => {
                let leaf = self.leaf(name)?;
                self.continuous |= !leaf.held;
                code.push(Instr::Load(leaf.at));
                depth + 1
            }
            Expr::Neg(a) | Expr::Abs(a) => {
                let d = self.emit(a, code, level + 1, depth)?;
                code.push(if matches!(e, Expr::Neg(_)) {
                    Instr::Neg
                } else {
                    Instr::Abs
                });
                d
            }
            Expr::Binary(op, a, b) => {
                let da = self.emit(a, code, level + 1, depth)?;
                let db = self.emit(b, code, level + 1, depth + 1)?;
                code.push(match op {
                    Op::Add => Instr::Add,
                    Op::Sub => Instr::Sub,
                    Op::Mul => Instr::Mul,
                    Op::Div => Instr::Div,
                });
                da.max(db)
            }
        })
    }
}

/// One instruction of a compiled expression (postfix).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Instr<L> {
    Const(f64),
    Time,
    Load(L),
    Neg,
    Abs,
    Add,
    Sub,
    Mul,
    Div,
}

/// Expressions this shallow are evaluated on a small stack.
const SHALLOW: usize = 8;

/// A test's code fits the `u16` bounds of [`Operand::Ops`]: two expressions per
/// comparison, each under MAX_NODES instructions when its last operand is emitted and
/// then at most one operator per level of nesting.
const CODE_FITS: () = assert!(2 * MAX_COMPARISONS * (MAX_NODES + MAX_DEPTH) <= u16::MAX as usize);

/// One side of a comparison: a single operand (the usual `variable >= constant` has
/// two), or instructions `start..end` of its test's code, on a stack of [`SHALLOW`]
/// values where `shallow`, else of [`MAX_DEPTH`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Operand<L> {
    Const(f64),
    Time,
    Load(L),
    Ops { start: u16, end: u16, shallow: bool },
}

/// A comparison, in the shape it is evaluated in: the usual one, a variable against
/// a constant, with no dispatch on its operands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Comparison<L> {
    /// `variable >= c` (`>` where strict), or `c <= variable`: margin `variable − c`.
    Above { leaf: L, c: f64, strict: bool },
    /// `variable <= c` (`<` where strict), or `c >= variable`: margin `c − variable`.
    Below { leaf: L, c: f64, strict: bool },
    /// `time >= c` (`>` where strict), or `c <= time`: margin `time − c`.
    Later { c: f64, strict: bool },
    /// `time <= c` (`<` where strict), or `c >= time`: margin `c − time`.
    Earlier { c: f64, strict: bool },
    Other {
        lhs: Operand<L>,
        cmp: Cmp,
        rhs: Operand<L>,
    },
}

impl<L: Copy> Comparison<L> {
    /// `lhs cmp rhs` in its shape. The margins are the same numbers either way
    /// (`a − b` or `b − a`), and so is whether it holds (`c <= a` is `a >= c`).
    fn of(lhs: Operand<L>, cmp: Cmp, rhs: Operand<L>) -> Comparison<L> {
        let strict = matches!(cmp, Cmp::Gt | Cmp::Lt);
        let above = matches!(cmp, Cmp::Gt | Cmp::Ge);
        match (lhs, rhs) {
            (Operand::Load(leaf), Operand::Const(c)) if above => {
                Comparison::Above { leaf, c, strict }
            }
            (Operand::Load(leaf), Operand::Const(c)) => Comparison::Below { leaf, c, strict },
            (Operand::Const(c), Operand::Load(leaf)) if above => {
                Comparison::Below { leaf, c, strict }
            }
            (Operand::Const(c), Operand::Load(leaf)) => Comparison::Above { leaf, c, strict },
            (Operand::Time, Operand::Const(c)) if above => Comparison::Later { c, strict },
            (Operand::Time, Operand::Const(c)) => Comparison::Earlier { c, strict },
            (Operand::Const(c), Operand::Time) if above => Comparison::Earlier { c, strict },
            (Operand::Const(c), Operand::Time) => Comparison::Later { c, strict },
            _ => Comparison::Other { lhs, cmp, rhs },
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Node<L> {
    Compare(Comparison<L>),
    All(Vec<Node<L>>),
    Any(Vec<Node<L>>),
}

/// Runs postfix instructions on a stack of `N` values (compilation bounded the depth,
/// so `top` stays within it; an operator always has its operands).
#[inline]
fn run<L: Copy, const N: usize>(code: &[Instr<L>], t: f64, load: &impl Fn(L) -> f64) -> f64 {
    let mut stack = [0.0f64; N];
    let mut top = 0usize;
    for instr in code {
        match *instr {
            Instr::Const(v) => {
                stack[top] = v;
                top += 1;
            }
            Instr::Time => {
                stack[top] = t;
                top += 1;
            }
            Instr::Load(leaf) => {
                stack[top] = load(leaf);
                top += 1;
            }
            Instr::Neg => stack[top - 1] = -stack[top - 1],
            Instr::Abs => stack[top - 1] = stack[top - 1].abs(),
            Instr::Add | Instr::Sub | Instr::Mul | Instr::Div => {
                top -= 1;
                let (a, b) = (stack[top - 1], stack[top]);
                stack[top - 1] = match *instr {
                    Instr::Add => a + b,
                    Instr::Sub => a - b,
                    Instr::Mul => a * b,
                    _ => a / b,
                };
            }
        }
    }
    stack[0]
}

/// A compiled condition: its comparisons, combined as written, the operands of each
/// a single load or constant where they can be. Testing the usual condition, one
/// comparison of a variable with a constant, is a load and a compare, with no call.
#[derive(Debug, Clone, PartialEq)]
pub struct Test<L> {
    node: Node<L>,
    /// The instructions of the operands that are expressions.
    code: Vec<Instr<L>>,
    /// It reads neither time nor a continuous variable: its margin only jumps.
    jumps: bool,
}

/// A condition's state at one time: whether it holds, and its margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub holds: bool,
    pub margin: f64,
}

impl<L: Copy> Test<L> {
    #[inline(always)]
    pub fn eval(&self, t: f64, load: &impl Fn(L) -> f64) -> State {
        self.node(&self.node, t, load)
    }

    /// A comparison is evaluated in place; only combinations recurse.
    #[inline(always)]
    fn node(&self, node: &Node<L>, t: f64, load: &impl Fn(L) -> f64) -> State {
        match node {
            Node::Compare(c) => self.compare(c, t, load),
            _ => self.combine(node, t, load),
        }
    }

    /// The least and greatest margins are found by `<` and `>`, which skip a NaN as
    /// `f64::min` and `max` do, in fewer instructions.
    #[inline(never)]
    fn combine(&self, node: &Node<L>, t: f64, load: &impl Fn(L) -> f64) -> State {
        match node {
            Node::Compare(c) => self.compare(c, t, load),
            Node::All(parts) => {
                let mut s = State {
                    holds: true,
                    margin: f64::INFINITY,
                };
                for p in parts {
                    let q = self.node(p, t, load);
                    s.holds &= q.holds;
                    if q.margin < s.margin {
                        s.margin = q.margin;
                    }
                }
                s
            }
            Node::Any(parts) => {
                let mut s = State {
                    holds: false,
                    margin: f64::NEG_INFINITY,
                };
                for p in parts {
                    let q = self.node(p, t, load);
                    s.holds |= q.holds;
                    if q.margin > s.margin {
                        s.margin = q.margin;
                    }
                }
                s
            }
        }
    }

    #[inline(always)]
    fn compare(&self, c: &Comparison<L>, t: f64, load: &impl Fn(L) -> f64) -> State {
        match *c {
            Comparison::Above { leaf, c, strict } => above(load(leaf), c, strict),
            Comparison::Below { leaf, c, strict } => below(load(leaf), c, strict),
            Comparison::Later { c, strict } => above(t, c, strict),
            Comparison::Earlier { c, strict } => below(t, c, strict),
            Comparison::Other { lhs, cmp, rhs } => {
                let (a, b) = (self.operand(lhs, t, load), self.operand(rhs, t, load));
                match cmp {
                    Cmp::Ge => above(a, b, false),
                    Cmp::Gt => above(a, b, true),
                    Cmp::Le => below(a, b, false),
                    Cmp::Lt => below(a, b, true),
                }
            }
        }
    }

    #[inline(always)]
    fn operand(&self, o: Operand<L>, t: f64, load: &impl Fn(L) -> f64) -> f64 {
        match o {
            Operand::Const(v) => v,
            Operand::Time => t,
            Operand::Load(leaf) => load(leaf),
            Operand::Ops {
                start,
                end,
                shallow,
            } => {
                let code = &self.code[usize::from(start)..usize::from(end)];
                if shallow {
                    run::<L, SHALLOW>(code, t, load)
                } else {
                    run::<L, MAX_DEPTH>(code, t, load)
                }
            }
        }
    }

    /// When the condition, which did not hold at `t0` (state `s0`) and holds at `t1` (state
    /// `s1`), started to hold: [`crossing_time`]. For a condition that jumps (its variables are
    /// all held, and it does not read time) it is `t1`. Between two communication points such a
    /// condition has no value to interpolate.
    pub fn crossing(&self, t0: f64, s0: State, t1: f64, s1: State) -> f64 {
        if self.jumps {
            t1
        } else {
            crossing_time(t0, s0, t1, s1)
        }
    }
}

/// `a >= b` (`a > b` where strict), margin `a − b`.
#[inline(always)]
fn above(a: f64, b: f64, strict: bool) -> State {
    State {
        holds: if strict { a > b } else { a >= b },
        margin: a - b,
    }
}

/// `a <= b` (`a < b` where strict), margin `b − a`.
#[inline(always)]
fn below(a: f64, b: f64, strict: bool) -> State {
    State {
        holds: if strict { a < b } else { a <= b },
        margin: b - a,
    }
}

/// Where a condition that did not hold at `t0` (state `s0`) and holds at `t1` (state `s1`)
/// started to hold. That is the zero of the margin interpolated linearly between the two
/// points, or `t1` where the margins do not bracket a zero (a condition that jumps, or a
/// NaN).
pub fn crossing_time(t0: f64, s0: State, t1: f64, s1: State) -> f64 {
    let (m0, m1) = (s0.margin, s1.margin);
    if m0 < 0.0 && m1 >= 0.0 && m0.is_finite() && m1.is_finite() {
        let t = t0 + (t1 - t0) * (-m0 / (m1 - m0));
        t.clamp(t0, t1)
    } else {
        t1
    }
}

impl fmt::Display for Op {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
        })
    }
}

impl fmt::Display for Cmp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Gt => ">",
            Cmp::Ge => ">=",
        })
    }
}

impl fmt::Display for Expr {
    /// Fully parenthesised below the top level, so the text reads back unambiguously.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn inner(e: &Expr, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            match e {
                Expr::Binary(..) => write!(f, "({e})"),
                _ => write!(f, "{e}"),
            }
        }
        match self {
            Expr::Const(v) => write!(f, "{v}"),
            Expr::Time => f.write_str("time"),
            Expr::Var(n) => f.write_str(n),
            Expr::Neg(e) => {
                f.write_str("-")?;
                inner(e, f)
            }
            Expr::Abs(e) => write!(f, "abs({e})"),
            Expr::Binary(op, a, b) => {
                inner(a, f)?;
                write!(f, " {op} ")?;
                inner(b, f)
            }
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let join = |f: &mut fmt::Formatter<'_>, cs: &[Condition], sep: &str| {
            for (i, c) in cs.iter().enumerate() {
                if i > 0 {
                    f.write_str(sep)?;
                }
                match c {
                    Condition::Compare(..) => write!(f, "{c}")?,
                    _ => write!(f, "({c})")?,
                }
            }
            Ok(())
        };
        match self {
            Condition::Compare(a, cmp, b) => write!(f, "{a} {cmp} {b}"),
            Condition::All(cs) => join(f, cs, " && "),
            Condition::Any(cs) => join(f, cs, " || "),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(n: &str) -> Expr {
        Expr::var(n)
    }

    /// Compiles with leaves as indices into a value vector (continuous variables).
    fn test_of(c: &Condition, names: &[&str]) -> Test<usize> {
        c.compile(&mut |n: &str| {
            names
                .iter()
                .position(|m| *m == n)
                .map(|at| Leaf { at, held: false })
                .ok_or_else(|| Error::Setup(format!("no {n}")))
        })
        .unwrap()
    }

    #[test]
    fn expressions_evaluate_in_order() {
        // (x - 2 t) / 4 + |-y| at x = 10, y = -3, t = 1: (10 - 2) / 4 + 3 = 5.
        let e = Expr::binary(
            Op::Add,
            Expr::binary(
                Op::Div,
                Expr::binary(
                    Op::Sub,
                    var("x"),
                    Expr::binary(Op::Mul, Expr::Const(2.0), Expr::Time),
                ),
                Expr::Const(4.0),
            ),
            Expr::abs(-var("y")),
        );
        let c = e.clone().compare(Cmp::Ge, Expr::Const(5.0));
        let t = test_of(&c, &["x", "y"]);
        let values = [10.0, -3.0];
        let s = t.eval(1.0, &|i| values[i]);
        assert_eq!(
            s,
            State {
                holds: true,
                margin: 0.0
            }
        );
        assert_eq!(e.to_string(), "((x - (2 * time)) / 4) + abs(-y)");
        assert_eq!(c.variables(), ["x", "y"]);
    }

    #[test]
    fn margins_combine_and_strictness_counts() {
        let a = var("a").compare(Cmp::Gt, Expr::Const(1.0));
        let b = var("b").compare(Cmp::Le, Expr::Const(5.0));
        let values = [1.0, 4.0];
        let load = |i: usize| values[i];
        let ta = test_of(&a, &["a", "b"]);
        // a = 1 is not > 1, with margin 0.
        assert_eq!(
            ta.eval(0.0, &load),
            State {
                holds: false,
                margin: 0.0
            }
        );
        let all = test_of(&a.clone().and(b.clone()), &["a", "b"]);
        assert_eq!(
            all.eval(0.0, &load),
            State {
                holds: false,
                margin: 0.0
            }
        );
        let any = test_of(&a.clone().or(b.clone()), &["a", "b"]);
        assert_eq!(
            any.eval(0.0, &load),
            State {
                holds: true,
                margin: 1.0
            }
        );
        assert_eq!(
            a.clone().and(b.clone()).and(a.clone()).to_string(),
            "a > 1 && b <= 5 && a > 1"
        );
    }

    #[test]
    fn names_resolve_once_and_errors_pass_through() {
        let c = var("x")
            .compare(Cmp::Ge, var("x"))
            .or(var("x").compare(Cmp::Lt, var("y")));
        let mut calls = Vec::new();
        let t = c
            .compile(&mut |n: &str| {
                calls.push(n.to_string());
                Ok(Leaf {
                    at: calls.len() - 1,
                    held: false,
                })
            })
            .unwrap();
        assert_eq!(calls, ["x", "y"]);
        assert!(t.eval(0.0, &|_| 1.0).holds);
        let e = c
            .compile(&mut |n: &str| -> Result<Leaf<usize>> { Err(Error::Setup(format!("no {n}"))) })
            .unwrap_err();
        assert_eq!(e.to_string(), "no x");
    }

    fn compile_any(c: &Condition) -> Result<Test<usize>> {
        c.compile(&mut |_: &str| Ok(Leaf { at: 0, held: false }))
    }

    #[test]
    fn deep_and_large_conditions_are_refused() {
        // Right-deep sums need a deep stack; left-deep ones and chains of negations a
        // deep recursion with a shallow stack: all are bounded by the nesting.
        let right = (0..40).fold(Expr::Const(1.0), |e, _| {
            Expr::binary(Op::Add, Expr::Const(1.0), e)
        });
        let left = (0..40).fold(Expr::Const(1.0), |e, _| {
            Expr::binary(Op::Add, e, Expr::Const(1.0))
        });
        let negations = (0..40).fold(var("x"), |e, _| -e);
        for e in [right, left, negations] {
            let err = compile_any(&e.compare(Cmp::Ge, Expr::Const(0.0))).unwrap_err();
            assert!(err.to_string().contains("nested too deeply"), "{err}");
        }
        // 31 levels are fine (the root is level 0).
        let ok = (0..31).fold(var("x"), |e, _| -e);
        assert!(compile_any(&ok.compare(Cmp::Ge, Expr::Const(0.0))).is_ok());
        // A balanced tree is shallow but may be large: 2^9 - 1 nodes.
        let mut wide = var("x");
        for _ in 0..8 {
            wide = Expr::binary(Op::Add, wide.clone(), wide);
        }
        let err = compile_any(&wide.compare(Cmp::Ge, Expr::Const(0.0))).unwrap_err();
        assert!(err.to_string().contains("more than 256 operands"), "{err}");
        // Alternating & and | nest; long flat ones count comparisons.
        let cmp = || var("x").compare(Cmp::Ge, Expr::Const(0.0));
        let nested = (0..40).fold(cmp(), |c, k| {
            let inner = Condition::All(vec![c]);
            if k % 2 == 0 {
                inner
            } else {
                Condition::Any(vec![inner])
            }
        });
        let err = compile_any(&nested).unwrap_err();
        assert!(err.to_string().contains("nested too deeply"), "{err}");
        let flat = (0..16).fold(cmp(), |c, _| c.and(cmp()));
        let err = compile_any(&flat).unwrap_err();
        assert!(
            err.to_string().contains("more than 16 comparisons"),
            "{err}"
        );
    }

    #[test]
    fn conditions_on_held_variables_jump() {
        // gear >= 3.5 on an Integer: from 3 to 4 it holds at the step's end, not at a
        // mid-step point nobody computed.
        let c = var("gear").compare(Cmp::Ge, Expr::Const(3.5));
        let s = |holds, margin| State { holds, margin };
        let (before, after) = (s(false, -0.5), s(true, 0.5));
        let held = c
            .compile(&mut |_: &str| Ok(Leaf { at: 0, held: true }))
            .unwrap();
        assert_eq!(held.crossing(1.0, before, 2.0, after), 2.0);
        let continuous = compile_any(&c).unwrap();
        assert_eq!(continuous.crossing(1.0, before, 2.0, after), 1.5);
        // With time in it, the margin moves between the points: interpolated.
        let timed = c.and(Expr::Time.compare(Cmp::Ge, Expr::Const(0.0)));
        let timed = timed
            .compile(&mut |_: &str| Ok(Leaf { at: 0, held: true }))
            .unwrap();
        assert_eq!(timed.crossing(1.0, before, 2.0, after), 1.5);
    }

    /// The shapes a comparison is evaluated in (a variable or the time against a constant,
    /// either way round) give what the comparison written out gives. That is its truth by the
    /// operator itself and its margin `a − b` or `b − a`, bit for bit, at infinities, zeros of
    /// both signs and NaN too.
    #[test]
    fn comparison_shapes_are_the_comparisons_written_out() {
        let values = [
            f64::NEG_INFINITY,
            -1.0,
            -0.0,
            0.0,
            1.0,
            2.5,
            f64::INFINITY,
            f64::NAN,
        ];
        let cmps = [Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge];
        for &x in &values {
            for &c in &values {
                for cmp in cmps {
                    let sides = [
                        (var("x"), Expr::Const(c), x, c),
                        (Expr::Const(c), var("x"), c, x),
                        (Expr::Time, Expr::Const(c), x, c),
                        (Expr::Const(c), Expr::Time, c, x),
                    ];
                    for (lhs, rhs, a, b) in sides {
                        let cond = lhs.compare(cmp, rhs);
                        let test = test_of(&cond, &["x"]);
                        assert!(
                            !matches!(test.node, Node::Compare(Comparison::Other { .. })),
                            "{cond} has its own shape"
                        );
                        // The time is x where the comparison reads it.
                        let got = test.eval(x, &|_| x);
                        let (holds, margin) = match cmp {
                            Cmp::Lt => (a < b, b - a),
                            Cmp::Le => (a <= b, b - a),
                            Cmp::Gt => (a > b, a - b),
                            Cmp::Ge => (a >= b, a - b),
                        };
                        assert_eq!(got.holds, holds, "{cond} at x = {x}");
                        assert_eq!(got.margin.to_bits(), margin.to_bits(), "{cond} at x = {x}");
                    }
                }
            }
        }
    }

    #[test]
    fn crossings_interpolate_the_margin() {
        // Margin -1 at t = 0 and 3 at t = 1: the zero is at t = 0.25.
        let s = |holds, margin| State { holds, margin };
        assert_eq!(crossing_time(0.0, s(false, -1.0), 1.0, s(true, 3.0)), 0.25);
        // No bracket (a jump from a NaN): the step's end.
        assert_eq!(
            crossing_time(0.0, s(false, f64::NAN), 1.0, s(true, 3.0)),
            1.0
        );
        // A strict comparison that fails at margin 0 and holds after.
        assert_eq!(crossing_time(2.0, s(false, 0.0), 3.0, s(true, 1.0)), 3.0);
    }
}
