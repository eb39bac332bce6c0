//! The connection graph of a system: which instance feeds which, where outputs react
//! directly to inputs (feedthrough), and the orders that follow from them.

use crate::model::{Causality, ModelDescription};

/// Whether some output of `md` depends directly on the variable at index `var`
/// (0-based). No outputs, no feedthrough. A missing `dependencies` attribute means
/// "depends on everything", and so does a description whose outputs are not listed in
/// `<ModelStructure><Outputs>` or with an unreadable list.
pub(super) fn has_feedthrough(md: &ModelDescription, var: usize) -> bool {
    if !md
        .variables()
        .iter()
        .any(|v| v.causality == Causality::Output)
    {
        return false;
    }
    let outputs = md.outputs();
    if outputs.is_empty() {
        return true;
    }
    outputs.iter().any(|o| match &o.dependencies {
        None => true,
        Some(deps) => deps.contains(&var),
    })
}

/// Orders nodes `0..n` so that each comes after its predecessors along `edges`
/// (Kahn's algorithm); ties go to the lower index, and a cycle is broken at its
/// lowest-index node. The flag says whether a cycle had to be broken: the graph is
/// acyclic exactly when repeatedly taking nodes without unplaced predecessors takes
/// them all.
pub fn topological_order(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, bool) {
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut cyclic = false;
    while order.len() < n {
        let ready = (0..n)
            .find(|&v| !placed[v] && !edges.iter().any(|&(a, b)| b == v && a != v && !placed[a]));
        // No node is free of unplaced predecessors: break the cycle at the first
        // unplaced node (there is one, as order.len() < n).
        let Some(v) = ready.or_else(|| {
            cyclic = true;
            (0..n).find(|&v| !placed[v])
        }) else {
            break;
        };
        placed[v] = true;
        order.push(v);
    }
    (order, cyclic)
}

/// The Gauss–Seidel order: the strongly connected components of the connection graph in
/// topological order. Inside a component (a loop of connections) the direct-feedthrough
/// edges decide. So an instance whose outputs react at once to its inputs steps after the
/// instances that feed it.
pub fn gauss_seidel_order(
    n: usize,
    edges: &[(usize, usize)],
    feedthrough: &[(usize, usize)],
) -> Vec<usize> {
    // Reachability by repeated relaxation: systems have a handful of instances.
    let mut reach = vec![vec![false; n]; n];
    for &(a, b) in edges {
        reach[a][b] = true;
    }
    for k in 0..n {
        let via = reach[k].clone();
        for row in reach.iter_mut().filter(|row| row[k]) {
            for (r, &v) in row.iter_mut().zip(&via) {
                *r |= v;
            }
        }
    }
    let component: Vec<usize> = (0..n)
        .map(|i| {
            // The lowest-index node of i's component (i itself at the latest).
            (0..n)
                .find(|&j| j == i || (reach[i][j] && reach[j][i]))
                .unwrap_or(i)
        })
        .collect();
    let between: Vec<(usize, usize)> = edges
        .iter()
        .map(|&(a, b)| (component[a], component[b]))
        .filter(|(a, b)| a != b)
        .collect();
    let mut order = Vec::with_capacity(n);
    for c in topological_order(n, &between)
        .0
        .into_iter()
        .filter(|&c| component[c] == c)
    {
        let members: Vec<usize> = (0..n).filter(|&i| component[i] == c).collect();
        let local = |i: usize| members.iter().position(|&m| m == i);
        let inner: Vec<(usize, usize)> = feedthrough
            .iter()
            .filter_map(|&(a, b)| Some((local(a)?, local(b)?)))
            .collect();
        order.extend(
            topological_order(members.len(), &inner)
                .0
                .into_iter()
                .map(|i| members[i]),
        );
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topological_orders() {
        assert_eq!(topological_order(3, &[]), (vec![0, 1, 2], false));
        assert_eq!(
            topological_order(3, &[(2, 0), (1, 0)]),
            (vec![1, 2, 0], false)
        );
        assert_eq!(
            topological_order(3, &[(0, 1), (1, 0), (2, 0)]),
            (vec![2, 0, 1], true)
        );
        assert!(topological_order(2, &[(0, 1), (1, 0)]).1);
        assert!(!topological_order(3, &[(0, 1), (1, 2), (0, 2)]).1);
        // A cycle behind an acyclic part is still found.
        assert_eq!(
            topological_order(4, &[(0, 1), (1, 2), (2, 3), (3, 2)]),
            (vec![0, 1, 2, 3], true)
        );
    }

    #[test]
    fn gauss_seidel_respects_feedthrough_inside_loops() {
        // 0 = engine, 1 = driveline, 2 = driver feeding the engine. The engine's
        // torque reacts directly to the driveline speed; the driveline has states.
        let edges = [(0, 1), (1, 0), (2, 0)];
        let feedthrough = [(1, 0), (2, 0)];
        assert_eq!(gauss_seidel_order(3, &edges, &feedthrough), [2, 1, 0]);
        // Without feedthrough information the loop keeps the declaration order.
        assert_eq!(gauss_seidel_order(3, &edges, &[]), [2, 0, 1]);
        // A chain.
        assert_eq!(gauss_seidel_order(3, &[(2, 1), (1, 0)], &[]), [2, 1, 0]);
    }

    fn md(structure: &str) -> ModelDescription {
        crate::fmi2::description::read(&format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="p" valueReference="1" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    {structure}"#
        ))
        .unwrap()
    }

    #[test]
    fn feedthrough_follows_the_dependencies() {
        let y = r#"<ScalarVariable name="y" valueReference="2" causality="output"><Real/></ScalarVariable>
  </ModelVariables>"#;
        let with = |outputs: &str| {
            md(&format!(
                "{y}<ModelStructure><Outputs>{outputs}</Outputs></ModelStructure></fmiModelDescription>"
            ))
        };
        // An FMU without outputs has nothing to feed through (a sink, a logger).
        let sink = md("</ModelVariables></fmiModelDescription>");
        assert!(!has_feedthrough(&sink, 0));
        assert!(!has_feedthrough(
            &with(r#"<Unknown index="3" dependencies=""/>"#),
            0
        ));
        let on_u = with(r#"<Unknown index="3" dependencies="1"/>"#);
        assert!(has_feedthrough(&on_u, 0));
        assert!(!has_feedthrough(&on_u, 1));
        // No dependencies attribute, or outputs not listed: on everything.
        assert!(has_feedthrough(&with(r#"<Unknown index="3"/>"#), 0));
        let unlisted = md(&format!("{y}</fmiModelDescription>"));
        assert!(has_feedthrough(&unlisted, 0));
    }
}
