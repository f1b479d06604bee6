//! The order of a Gauss–Seidel exchange: which connections must wait for which, from the
//! FMUs' declared direct feedthrough (ModelStructure/Outputs), and the algebraic loops that
//! have no such order.

use std::collections::HashMap;

use model_description::{Causality, ModelDescription};

use crate::system::{System, VarRef};

/// Which inputs of its own component each connection's start output depends on, and the
/// resulting order: `Ok(level per connection)` (0 = reads an output that depends on no
/// connected input), or `Err(cycle)` with the variables around an algebraic loop.
pub fn dependency_levels(system: &System) -> Result<Vec<usize>, Vec<String>> {
    let connections = system.connections();
    // deps[c] = the connections whose end feeds the input that connection c's start
    // output depends on.
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); connections.len()];
    let mut by_end: HashMap<VarRef, usize> = HashMap::new();
    for (i, c) in connections.iter().enumerate() {
        by_end.insert(c.end, i);
    }
    for (i, c) in connections.iter().enumerate() {
        for input in output_dependencies(system, c.start) {
            if let Some(&j) = by_end.get(&input) {
                preds[i].push(j);
            }
        }
    }
    // Kahn's algorithm with levels.
    let n = connections.len();
    let mut level = vec![0usize; n];
    let mut remaining: Vec<usize> = preds.iter().map(Vec::len).collect();
    let mut succs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in preds.iter().enumerate() {
        for &j in p {
            succs[j].push(i);
        }
    }
    let mut ready: Vec<usize> = (0..n).filter(|&i| remaining[i] == 0).collect();
    let mut done = 0;
    while let Some(j) = ready.pop() {
        done += 1;
        for &i in &succs[j] {
            level[i] = level[i].max(level[j] + 1);
            remaining[i] -= 1;
            if remaining[i] == 0 {
                ready.push(i);
            }
        }
    }
    if done == n {
        return Ok(level);
    }
    // Walk predecessors among the unfinished connections until one repeats.
    let Some(start) = (0..n).find(|&i| remaining[i] > 0) else {
        return Ok(level);
    };
    let mut path = vec![start];
    let mut seen: HashMap<usize, usize> = HashMap::from([(start, 0)]);
    let mut at = start;
    let cycle = loop {
        let Some(&next) = preds[at].iter().find(|&&j| remaining[j] > 0) else {
            break path.clone();
        };
        if let Some(&pos) = seen.get(&next) {
            break path[pos..].to_vec();
        }
        seen.insert(next, path.len());
        path.push(next);
        at = next;
    };
    // `cycle` runs against the data flow (each entry feeds the previous one); name it
    // in flow order: start → end → (feedthrough) next start → ...
    let mut names = Vec::new();
    for &i in cycle.iter().rev() {
        let c = &connections[i];
        names.push(system.variable_name(c.start));
        names.push(system.variable_name(c.end));
    }
    if let Some(first) = names.first().cloned() {
        names.push(first);
    }
    Err(names)
}

/// The inputs of `output`'s component that `output` depends on directly
/// (ModelStructure/Outputs; no `dependencies` attribute, or an output missing from the
/// list, means all inputs: the safe assumption).
pub fn output_dependencies(system: &System, output: VarRef) -> Vec<VarRef> {
    let model = system.components()[output.component].model();
    let inputs: Vec<usize> = match declared_dependencies(model, output.variable) {
        Some(list) => list
            .into_iter()
            .filter(|&i| model.model_variables[i].causality == Causality::Input)
            .collect(),
        None => (0..model.model_variables.len())
            .filter(|&i| model.model_variables[i].causality == Causality::Input)
            .collect(),
    };
    inputs
        .into_iter()
        .map(|variable| VarRef {
            component: output.component,
            variable,
        })
        .collect()
}

/// What ModelStructure/Outputs declares that output `variable` (an index into
/// ModelVariables) depends on directly, as indices into ModelVariables: `None` when it
/// declares nothing (no `dependencies` attribute, or the output is not listed), which FMI
/// 2.0 reads as "depends on every input"; references outside the list are dropped.
pub fn declared_dependencies(model: &ModelDescription, variable: usize) -> Option<Vec<usize>> {
    let unknown = model
        .model_structure
        .outputs
        .iter()
        .find(|u| usize::try_from(u.index).ok() == Some(variable + 1))?;
    let list = unknown.dependencies.as_ref()?;
    Some(
        list.iter()
            .filter_map(|&d| {
                let i = usize::try_from(d).ok()?.checked_sub(1)?;
                (i < model.model_variables.len()).then_some(i)
            })
            .collect(),
    )
}
