//! Grid axes that change nothing: every value of the axis gives the same inputs to the run, for
//! each combination of the other axes' values. The caller says what a case's inputs are (for a
//! scenario: its settings after profiles and aliases are resolved, see
//! `sttrack_io::sweep::Runner::resolved_inputs`).

use super::{Grid, Outcome};

/// The indices of the axes of `grid` that change nothing: axis `k` (of two or more values) is
/// inert when, for every combination of the other axes' values, the cases of all of `k`'s
/// values have equal inputs. `inputs[i]` are the inputs of case `i` (index order, as
/// [`Grid::case`] numbers them); `None` (not known) equals nothing, so an axis with such a case
/// is never reported. An `inputs` of the wrong length gives no axis.
///
/// ```
/// use sttrack::sweep::{Grid, inert_axes};
/// let g = Grid::parse("a=1,2; b=x,y,z", |_, _| Ok(())).unwrap();
/// // the inputs depend on `a` only (case index = 3·a + b)
/// let inputs: Vec<Option<i64>> = g.cases().iter().map(|c| Some((c.index / 3) as i64)).collect();
/// assert_eq!(inert_axes(&g, &inputs), vec![1]);
/// ```
pub fn inert_axes<T: PartialEq>(grid: &Grid, inputs: &[Option<T>]) -> Vec<usize> {
    if inputs.len() != grid.len() {
        return Vec::new();
    }
    let mut stride = 1_usize;
    let mut strides = vec![0; grid.axes.len()];
    for (k, axis) in grid.axes.iter().enumerate().rev() {
        strides[k] = stride;
        stride = stride.saturating_mul(axis.values.len());
    }
    let same = |i: usize, j: usize| matches!((inputs.get(i), inputs.get(j)), (Some(Some(a)), Some(Some(b))) if a == b);
    grid.axes
        .iter()
        .enumerate()
        .filter(|(k, axis)| {
            let (n, s) = (axis.values.len(), strides[*k]);
            n > 1
                && (0..inputs.len())
                    .filter(|i| (i / s) % n == 0)
                    .all(|i| (1..n).all(|v| same(i, i + v * s)))
        })
        .map(|(k, _)| k)
        .collect()
}

/// The indices of the axes of `grid` that changed no metric of the cases run: as
/// [`inert_axes`], with two cases' metrics equal when every metric agrees within `rel_tol` of
/// the larger magnitude (absolutely for magnitudes below 1). `outcomes` are the cases
/// run, in any order; a case missing or failed equals nothing, so an axis with such a case is
/// never reported. It catches the axis whose settings differ but whose effect cancels (a
/// localisation latency the controller's compensation predicts exactly: the metrics of 0 and
/// 0.1 s agree to 10⁻¹⁰). Use a `rel_tol` well above the solver's rounding (10⁻⁶).
///
/// ```
/// use sttrack::sweep::{Grid, Outcome, ineffective_axes};
/// let g = Grid::parse("a=1,2; b=3,4", |_, _| Ok(())).unwrap();
/// // the metric depends on `a` only, `b` moves it by one part in 10¹⁰
/// let out: Vec<Outcome<Vec<f64>>> = g.cases().into_iter()
///     .map(|c| { let m = (1 + c.index / 2) as f64 * (1.0 + 1e-10 * (c.index % 2) as f64);
///                Outcome { case: c, result: Ok(vec![m]) } })
///     .collect();
/// assert_eq!(ineffective_axes(&g, &out, 1e-6), vec![1]);
/// ```
pub fn ineffective_axes(grid: &Grid, outcomes: &[Outcome<Vec<f64>>], rel_tol: f64) -> Vec<usize> {
    let mut metrics: Vec<Option<Close<'_>>> = vec![None; grid.len()];
    for o in outcomes {
        if let (Some(slot), Ok(m)) = (metrics.get_mut(o.case.index), &o.result) {
            *slot = Some(Close { m, rel_tol });
        }
    }
    inert_axes(grid, &metrics)
}

/// Metrics compared within a relative tolerance.
#[derive(Clone, Copy)]
struct Close<'a> {
    m: &'a [f64],
    rel_tol: f64,
}

impl PartialEq for Close<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.m.len() == other.m.len()
            && self.m.iter().zip(other.m).all(|(a, b)| {
                (a.is_nan() && b.is_nan())
                    || (a - b).abs() <= self.rel_tol * a.abs().max(b.abs()).max(1.0)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Value;

    fn grid(text: &str) -> Grid {
        Grid::parse(text, |_, _| Ok(())).unwrap()
    }

    /// `b` matters only when `a` = 2 (as a latency matters only with a localisation that has
    /// one): it is not inert, since one combination of the others shows a difference; `c`
    /// never matters.
    #[test]
    fn an_axis_that_matters_in_one_combination_is_not_inert() {
        let g = grid("a=1,2; b=10,20; c=p,q,r");
        let inputs: Vec<Option<(bool, Option<Value>)>> = g
            .cases()
            .iter()
            .map(|c| {
                let a2 = c.get("a") == Some(&Value::Int(2));
                Some((a2, a2.then(|| c.get("b").cloned()).flatten()))
            })
            .collect();
        assert_eq!(inert_axes(&g, &inputs), vec![2]);
        // with `a` held at 1 `b` is inert too
        let g1 = grid("a=1; b=10,20; c=p,q,r");
        let inputs: Vec<Option<i64>> = vec![Some(1); 6];
        assert_eq!(
            inert_axes(&g1, &inputs),
            vec![1, 2],
            "a single value is never inert"
        );
    }

    #[test]
    fn unknown_inputs_and_wrong_lengths_report_nothing() {
        let g = grid("a=1,2");
        assert_eq!(inert_axes(&g, &[Some(1), None]), Vec::<usize>::new());
        assert_eq!(inert_axes::<i32>(&g, &[None, None]), Vec::<usize>::new());
        assert_eq!(inert_axes(&g, &[Some(1)]), Vec::<usize>::new());
        assert_eq!(inert_axes(&g, &[Some(1), Some(1)]), vec![0]);
    }
}
