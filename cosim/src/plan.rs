//! The master's plan, made once before a run so that the step loop does no lookup and no
//! allocation: value-reference arrays and buffers for every group of connections
//! ([`Transfer`]: one `fmi2Get*` and one `fmi2Set*` per group) and for every group of
//! recorded columns ([`RecordGroup`]: one `fmi2Get*` per group and row).

use model_description::{BaseType, Causality};

use crate::fmi2::FmiError;
use crate::isolate::Slave;
use crate::order;
use crate::system::{System, VarRef};

/// Values of one base type, as an FMI call reads or writes them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Buffer {
    Real(Vec<f64>),
    Integer(Vec<i32>),
    Boolean(Vec<bool>),
    String(Vec<String>),
}

impl Buffer {
    fn new(kind: BaseType, n: usize) -> Buffer {
        match kind {
            BaseType::Real => Buffer::Real(vec![0.0; n]),
            BaseType::Integer => Buffer::Integer(vec![0; n]),
            BaseType::Boolean => Buffer::Boolean(vec![false; n]),
            BaseType::String => Buffer::String(vec![String::new(); n]),
        }
    }

    /// `fmi2Get*` of `vrs` into the buffer.
    #[inline(always)]
    fn get(&mut self, inst: &mut Slave, vrs: &[u32]) -> Result<(), FmiError> {
        match self {
            Buffer::Real(v) => inst.get_real(vrs, v).map(drop),
            Buffer::Integer(v) => inst.get_integer(vrs, v).map(drop),
            Buffer::Boolean(v) => inst.get_boolean(vrs, v).map(drop),
            Buffer::String(v) => {
                *v = inst.get_string(vrs)?;
                Ok(())
            }
        }
    }

    /// `fmi2Set*` of `vrs` from the buffer's first `vrs.len()` values.
    #[inline(always)]
    fn set(&self, inst: &mut Slave, vrs: &[u32]) -> Result<(), FmiError> {
        match self {
            Buffer::Real(v) => inst.set_real(vrs, &v[..vrs.len()]),
            Buffer::Integer(v) => inst.set_integer(vrs, v),
            Buffer::Boolean(v) => inst.set_boolean(vrs, v),
            Buffer::String(v) => inst.set_string(vrs, v),
        }
        .map(drop)
    }
}

/// The connections from one component to another, of one base type, at one dependency
/// level: what one exchange moves with one get and one set.
#[derive(Debug)]
pub(crate) struct Transfer {
    pub src: usize,
    pub dst: usize,
    /// The connected outputs (one per `dst_vrs`), then any recorded Real outputs of `src`
    /// read with them ([`share_transfers`]): one `fmi2GetReal` for both.
    src_vrs: Vec<u32>,
    dst_vrs: Vec<u32>,
    buffer: Buffer,
}

impl Transfer {
    /// Reads the source outputs.
    #[inline(always)]
    pub fn get(&mut self, instances: &mut [Slave]) -> Result<(), FmiError> {
        self.buffer.get(&mut instances[self.src], &self.src_vrs)
    }

    /// Writes them to the destination inputs.
    #[inline(always)]
    pub fn set(&self, instances: &mut [Slave]) -> Result<(), FmiError> {
        self.buffer.set(&mut instances[self.dst], &self.dst_vrs)
    }
}

/// Groups the system's connections by (dependency level, source, destination, base type),
/// in that order, so that a Gauss–Seidel exchange in plan order respects the levels.
pub(crate) fn transfers(system: &System, levels: &[usize]) -> Vec<Transfer> {
    let mut keyed: Vec<(usize, usize, usize, BaseType, usize)> = system
        .connections()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let kind = system.variable(c.start).base_type();
            (levels[i], c.start.component, c.end.component, kind, i)
        })
        .collect();
    keyed.sort();
    let mut out: Vec<(BaseType, Transfer)> = Vec::new();
    let mut last_key = None;
    for (level, src, dst, kind, i) in keyed {
        let c = &system.connections()[i];
        if last_key != Some((level, src, dst, kind)) {
            out.push((
                kind,
                Transfer {
                    src,
                    dst,
                    src_vrs: Vec::new(),
                    dst_vrs: Vec::new(),
                    buffer: Buffer::Real(Vec::new()),
                },
            ));
            last_key = Some((level, src, dst, kind));
        }
        if let Some((_, t)) = out.last_mut() {
            t.src_vrs.push(system.variable(c.start).value_reference);
            t.dst_vrs.push(system.variable(c.end).value_reference);
        }
    }
    out.into_iter()
        .map(|(kind, mut t)| {
            t.buffer = Buffer::new(kind, t.src_vrs.len());
            t
        })
        .collect()
}

/// The value references of one component that the master reads after each step (its
/// outputs that the exchange reads, its recorded columns), per type: what a worker
/// prefetches ([`Slave::set_prefetch`]). Strings are not prefetched.
#[derive(Debug, Default, Clone, PartialEq)]
pub(crate) struct Prefetch {
    pub reals: Vec<u32>,
    pub integers: Vec<u32>,
    pub booleans: Vec<u32>,
}

impl Prefetch {
    fn add(&mut self, buffer: &Buffer, vrs: &[u32]) {
        let list = match buffer {
            Buffer::Real(_) => &mut self.reals,
            Buffer::Integer(_) => &mut self.integers,
            Buffer::Boolean(_) => &mut self.booleans,
            Buffer::String(_) => return,
        };
        list.extend_from_slice(vrs);
        list.sort_unstable();
        list.dedup();
    }
}

/// Per component (of `components`), what a worker prefetches for `transfers` and `records`.
pub(crate) fn prefetch(
    components: usize,
    transfers: &[Transfer],
    records: &[RecordGroup],
) -> Vec<Prefetch> {
    let mut out = vec![Prefetch::default(); components];
    for t in transfers {
        out[t.src].add(&t.buffer, &t.src_vrs);
    }
    for g in records {
        out[g.component].add(&g.buffer, &g.vrs);
    }
    out
}

/// The recorded columns of one component and one base type.
#[derive(Debug)]
pub(crate) struct RecordGroup {
    component: usize,
    vrs: Vec<u32>,
    /// Per value: its place in the row (`time` is 0), or for Strings its index among the
    /// String columns.
    places: Vec<usize>,
    /// For Reals whose places are one contiguous run: the first, so values go straight
    /// into the row.
    direct: Option<usize>,
    /// For Reals that an exchange has just read, every one of them: per value, the
    /// transfer and the index in its buffer ([`share_transfers`]). Right after an
    /// exchange the row takes them from there, with no `fmi2GetReal` of its own.
    shared: Option<Vec<(usize, usize)>>,
    /// When `shared` is one run `k, k+1, ..` of one transfer `i`'s buffer: `(i, k)`.
    shared_run: Option<(usize, usize)>,
    /// Otherwise, when every value of `shared` is in one transfer `i`'s buffer: `i` and
    /// the index of each value there (in the order of the group's values).
    shared_one: Option<(usize, Vec<usize>)>,
    buffer: Buffer,
}

/// The recorded columns as groups, the column names (without `time`), and the indices
/// (into the names) of the String columns.
pub(crate) fn records(
    system: &System,
    columns: &[VarRef],
) -> (Vec<RecordGroup>, Vec<String>, Vec<usize>) {
    let mut groups: Vec<(BaseType, RecordGroup)> = Vec::new();
    let mut names = Vec::with_capacity(columns.len());
    let mut string_columns = Vec::new();
    for (j, &v) in columns.iter().enumerate() {
        let var = system.variable(v);
        let kind = var.base_type();
        let place = if kind == BaseType::String {
            string_columns.push(j);
            string_columns.len() - 1
        } else {
            j + 1
        };
        let g = match groups
            .iter_mut()
            .position(|(k, g)| *k == kind && g.component == v.component)
        {
            Some(i) => &mut groups[i].1,
            None => {
                groups.push((
                    kind,
                    RecordGroup {
                        component: v.component,
                        vrs: Vec::new(),
                        places: Vec::new(),
                        direct: None,
                        shared: None,
                        shared_run: None,
                        shared_one: None,
                        buffer: Buffer::Real(Vec::new()),
                    },
                ));
                &mut groups.last_mut().expect("just pushed").1
            }
        };
        g.vrs.push(var.value_reference);
        g.places.push(place);
        names.push(system.variable_name(v));
    }
    // Components in system order, then Real, Integer, Boolean, String: the order of the
    // calls at each row.
    groups.sort_by_key(|(kind, g)| (g.component, type_rank(*kind)));
    let groups = groups
        .into_iter()
        .map(|(kind, mut g)| {
            let contiguous = g.places.windows(2).all(|w| w[1] == w[0] + 1);
            g.direct = (kind == BaseType::Real && contiguous).then(|| g.places[0]);
            g.buffer = Buffer::new(kind, g.vrs.len());
            g
        })
        .collect();
    (groups, names, string_columns)
}

/// Lets every Real record group whose values an exchange reads take them from the
/// exchange's buffers ([`RecordGroup::read`] with `after_exchange`). A transfer's buffer
/// still holds its source's current output at the end of the exchange unless an input
/// that output depends on (ModelStructure, as [`order::output_dependencies`] reads it:
/// every input when nothing is declared) is set after the transfer's get: with
/// Gauss–Seidel (each transfer gets, then sets) by this or a later transfer, with Jacobi
/// (every get, then every set) by any.
///
/// A recorded Real output that no exchange reads is added to the get of a Real transfer
/// from its component after which it is fresh in that sense (the last such transfer):
/// the same value as a get of its own after the exchange, with one FMI call fewer per
/// row. Any other value (not an output, or no such transfer) the group reads from the
/// FMU itself.
pub(crate) fn share_transfers(
    system: &System,
    columns: &[VarRef],
    records: &mut [RecordGroup],
    transfers: &mut [Transfer],
    jacobi: bool,
) {
    let fresh = |transfers: &[Transfer], i: usize, output: VarRef| {
        let inputs: Vec<u32> = order::output_dependencies(system, output)
            .into_iter()
            .map(|v| system.variable(v).value_reference)
            .collect();
        let later = if jacobi { 0 } else { i };
        !transfers[later..]
            .iter()
            .any(|t| t.dst == output.component && t.dst_vrs.iter().any(|vr| inputs.contains(vr)))
    };
    for g in records.iter_mut() {
        if !matches!(g.buffer, Buffer::Real(_)) {
            continue;
        }
        let real_from = |t: &Transfer| t.src == g.component && matches!(t.buffer, Buffer::Real(_));
        // Per value: where an exchange reads it (transfer, index), or the transfer to add
        // it to; all of them, or none (the group then makes its own get).
        let reads: Option<Vec<Result<(usize, usize), usize>>> = g
            .places
            .iter()
            .zip(&g.vrs)
            .map(|(&place, vr)| {
                let output = columns[place - 1];
                let read = transfers.iter().enumerate().find_map(|(i, t)| {
                    let k = t.src_vrs.iter().position(|v| v == vr)?;
                    (real_from(t) && fresh(transfers, i, output)).then_some((i, k))
                });
                match read {
                    Some(at) => Some(Ok(at)),
                    None if system.variable(output).causality == Causality::Output => (0
                        ..transfers.len())
                        .rev()
                        .find(|&i| real_from(&transfers[i]) && fresh(transfers, i, output))
                        .map(Err),
                    None => None,
                }
            })
            .collect();
        let found = reads.map(|reads| {
            reads
                .into_iter()
                .zip(&g.vrs)
                .map(|(read, &vr)| {
                    read.unwrap_or_else(|i| {
                        let t = &mut transfers[i];
                        t.src_vrs.push(vr);
                        t.buffer = Buffer::new(BaseType::Real, t.src_vrs.len());
                        (i, t.src_vrs.len() - 1)
                    })
                })
                .collect::<Vec<_>>()
        });
        g.shared_one = found.as_ref().and_then(|f| {
            let &(i, _) = f.first()?;
            f.iter()
                .all(|&(ij, _)| ij == i)
                .then(|| (i, f.iter().map(|&(_, k)| k).collect()))
        });
        g.shared_run = found.as_ref().and_then(|f| {
            let &(i, k) = f.first()?;
            let run = f
                .iter()
                .enumerate()
                .all(|(j, &(ij, kj))| ij == i && kj == k + j);
            run.then_some((i, k))
        });
        g.shared = found;
    }
}

fn type_rank(kind: BaseType) -> u8 {
    match kind {
        BaseType::Real => 0,
        BaseType::Integer => 1,
        BaseType::Boolean => 2,
        BaseType::String => 3,
    }
}

impl RecordGroup {
    /// Reads this group's values into `row` (numbers; Integers and Booleans as exact
    /// `f64`, Booleans as 0 and 1) or `strings`.
    ///
    /// `after_exchange`: an exchange ([`Transfer::get`] of every transfer) has just run, so
    /// that a group [`share_transfers`] found in the transfers' buffers is copied from them.
    #[inline]
    pub fn read(
        &mut self,
        instances: &mut [Slave],
        transfers: &[Transfer],
        after_exchange: bool,
        row: &mut [f64],
        strings: &mut [String],
    ) -> Result<(), FmiError> {
        if after_exchange && self.shared.is_some() {
            self.read_shared(transfers, row);
            return Ok(());
        }
        self.read_own(instances, row, strings)
    }

    /// [`RecordGroup::read`] from the transfers' buffers (`shared` is `Some`).
    #[inline]
    fn read_shared(&self, transfers: &[Transfer], row: &mut [f64]) {
        if let Some(shared) = &self.shared {
            // One run of one transfer's buffer into one run of the row (the usual case:
            // an array output, recorded whole): a single copy.
            if let (Some(start), Some((i, k))) = (self.direct, self.shared_run)
                && let Buffer::Real(v) = &transfers[i].buffer
            {
                // A few values: a loop, not a call of memcpy.
                let n = shared.len();
                for (x, &y) in row[start..start + n].iter_mut().zip(&v[k..k + n]) {
                    *x = y;
                }
                return;
            }
            if let (Some(start), Some((i, ks))) = (self.direct, &self.shared_one)
                && let Buffer::Real(v) = &transfers[*i].buffer
            {
                for (x, &k) in row[start..start + ks.len()].iter_mut().zip(ks) {
                    *x = v[k];
                }
                return;
            }
            for (&p, &(i, k)) in self.places.iter().zip(shared) {
                if let Buffer::Real(v) = &transfers[i].buffer {
                    row[p] = v[k];
                }
            }
        }
    }

    /// [`RecordGroup::read`] by a get of its own, out of the way of the shared reads.
    #[inline(never)]
    fn read_own(
        &mut self,
        instances: &mut [Slave],
        row: &mut [f64],
        strings: &mut [String],
    ) -> Result<(), FmiError> {
        let inst = &mut instances[self.component];
        if let (Some(start), Buffer::Real(_)) = (self.direct, &self.buffer) {
            let end = start + self.vrs.len();
            return inst.get_real(&self.vrs, &mut row[start..end]).map(drop);
        }
        self.buffer.get(inst, &self.vrs)?;
        match &mut self.buffer {
            Buffer::Real(v) => {
                for (&p, &x) in self.places.iter().zip(v.iter()) {
                    row[p] = x;
                }
            }
            Buffer::Integer(v) => {
                for (&p, &x) in self.places.iter().zip(v.iter()) {
                    row[p] = f64::from(x);
                }
            }
            Buffer::Boolean(v) => {
                for (&p, &x) in self.places.iter().zip(v.iter()) {
                    row[p] = if x { 1.0 } else { 0.0 };
                }
            }
            Buffer::String(v) => {
                for (&p, x) in self.places.iter().zip(v.iter_mut()) {
                    std::mem::swap(&mut strings[p], x);
                }
            }
        }
        Ok(())
    }
}
