//! Projection rounds: the solver the fold guards share.
//!
//! Each guard ([`crate::fold::limit_weights`], [`crate::fold::limit_scales`],
//! [`crate::rotate::limit_rotation_weights`]) keeps one number per vertex (a weight or a scale
//! factor) and a bound per triangle. A round visits the triangles, and every triangle that
//! breaks its bound pushes its vertices' numbers (least norm) onto it; each vertex then moves by
//! the mean of its pushes (Jacobi, so the result does not depend on the triangle order and a
//! symmetric mesh keeps symmetric numbers), clamped to its range.
//!
//! A triangle that kept its bound and none of whose numbers changed keeps it still, so a round
//! visits only the triangles that broke their bound in the last one and those touching a number
//! it changed, in triangle order: the same sums in the same order as a sweep of every triangle,
//! at the cost of the moving front rather than of the group.
//!
//! Where the bounds conflict (a fixed feature point too close to a fixed border), the rounds
//! never settle. With a stall limit, they stop once they have made no progress for that many
//! rounds, and the numbers go back to the best state seen (fewest triangles turned over, then
//! least excess over its bound of the worst triangle). Progress is a new least number of triangles turned
//! over while some are, and after that a worst excess [`PROGRESS`] below the last progress.

/// Most rounds.
pub const MAX_ROUNDS: usize = 2000;

/// Rounds without progress after which the guards stop where their bounds conflict.
pub const STALL_ROUNDS: usize = 200;

/// How much the worst excess must fall (relative) to count as progress for the stall limit.
pub const PROGRESS: f64 = 0.01;

/// What one triangle's visit found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Verdict {
    /// The triangle breaks its bound (it will be visited again).
    pub violated: bool,
    /// The triangle is turned over (counted for the best state).
    pub flipped: bool,
    /// How far past its bound it is, at its worst sample.
    pub excess: f64,
}

/// The pushes of one round, gathered per vertex.
pub struct Pushes {
    /// Per vertex, the sum of its pushes and their count, side by side: one cache line per
    /// push on a large mesh, where pushes land all over it.
    acc: Vec<(f64, u32)>,
    touched: Vec<usize>,
}

impl Pushes {
    fn new(n: usize) -> Self {
        Pushes {
            acc: vec![(0.0, 0); n],
            touched: Vec::new(),
        }
    }

    /// Asks vertex `v` to move by `delta` (one of the pushes it averages).
    pub fn push(&mut self, v: usize, delta: f64) {
        let Some((a, c)) = self.acc.get_mut(v) else {
            return;
        };
        if *c == 0 {
            self.touched.push(v);
        }
        *a += delta;
        *c += 1;
    }
}

/// The triangles of each vertex, in compressed rows.
struct Incidence {
    start: Vec<u32>,
    tris: Vec<u32>,
}

impl Incidence {
    fn new(tris: &[[usize; 3]], n: usize) -> Self {
        let mut start = vec![0u32; n + 1];
        for t in tris {
            for &v in t.iter().filter(|v| **v < n) {
                start[v + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut of = vec![0u32; start[n] as usize];
        for (r, t) in tris.iter().enumerate() {
            for &v in t.iter().filter(|v| **v < n) {
                of[fill[v] as usize] = r as u32;
                fill[v] += 1;
            }
        }
        Incidence { start, tris: of }
    }

    fn of(&self, v: usize) -> &[u32] {
        &self.tris[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// The triangles the next round visits.
struct Front {
    queued: Vec<bool>,
    next: Vec<u32>,
}

impl Front {
    fn wake(&mut self, t: u32) {
        if let Some(q) = self.queued.get_mut(t as usize)
            && !*q
        {
            *q = true;
            self.next.push(t);
        }
    }

    /// The woken triangles in triangle order; the front is empty after.
    fn take(&mut self) -> Vec<u32> {
        let mut next = std::mem::take(&mut self.next);
        // A large set is read off the flags in one pass, a small one sorted.
        if next.len() > self.queued.len() / 32 {
            next.clear();
            for (t, q) in self.queued.iter_mut().enumerate() {
                if *q {
                    next.push(t as u32);
                    *q = false;
                }
            }
        } else {
            next.sort_unstable();
            for &t in &next {
                self.queued[t as usize] = false;
            }
        }
        next
    }
}

/// How the rounds ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Rounds run.
    pub rounds: usize,
    /// Every triangle kept its bound.
    pub settled: bool,
}

/// Runs projection rounds over `tris` (corners index `values`; triangles with a corner out of
/// range are never visited) until every triangle keeps its bound, [`MAX_ROUNDS`] pass, or (with
/// `stall`) no progress is made for `stall` rounds; `values` stay within `range`.
///
/// `visit(t, values, pushes)` checks triangle `t` against its bound at the current `values`,
/// pushes its free corners where it breaks it, and says what it found.
pub fn run(
    tris: &[[usize; 3]],
    values: &mut [f64],
    range: (f64, f64),
    stall: Option<usize>,
    mut visit: impl FnMut(usize, &[f64], &mut Pushes) -> Verdict,
) -> Outcome {
    let n = values.len();
    let incidence = Incidence::new(tris, n);
    let mut pushes = Pushes::new(n);
    let mut front = Front {
        queued: vec![false; tris.len()],
        next: Vec::new(),
    };
    let mut active: Vec<u32> = (0..tris.len() as u32)
        .filter(|&t| tris[t as usize].iter().all(|&v| v < n))
        .collect();
    // The best state seen, as changes to undo since then.
    let mut best: Option<(usize, f64)> = None;
    let mut undo: Vec<(usize, f64)> = Vec::new();
    let mut progress = (usize::MAX, f64::INFINITY);
    let mut since = 0usize;
    let mut outcome = Outcome {
        rounds: 0,
        settled: false,
    };
    while outcome.rounds < MAX_ROUNDS {
        outcome.rounds += 1;
        let (mut flipped, mut excess) = (0usize, 0.0f64);
        for &t in &active {
            let v = visit(t as usize, values, &mut pushes);
            if v.violated {
                front.wake(t);
            }
            flipped += usize::from(v.flipped);
            excess = excess.max(v.excess);
        }
        if front.next.is_empty() {
            outcome.settled = true;
            undo.clear();
            break;
        }
        if let Some(limit) = stall {
            if best.is_none_or(|b| (flipped, excess) < b) {
                best = Some((flipped, excess));
                undo.clear();
            }
            // While triangles are turned over, only turning fewer is progress; after, a
            // smaller excess.
            if flipped < progress.0 || (flipped == 0 && excess < progress.1 * (1.0 - PROGRESS)) {
                progress = (flipped, excess);
                since = 0;
            } else {
                since += 1;
                if since >= limit {
                    // The pushes of this round are not applied: the state is the one visited.
                    for &v in &pushes.touched {
                        pushes.acc[v] = (0.0, 0);
                    }
                    pushes.touched.clear();
                    break;
                }
            }
        }
        for &v in &pushes.touched {
            let (sum, count) = std::mem::take(&mut pushes.acc[v]);
            let new = (values[v] + sum / f64::from(count)).clamp(range.0, range.1);
            if new != values[v] {
                if stall.is_some() {
                    undo.push((v, values[v]));
                }
                values[v] = new;
                for &t in incidence.of(v) {
                    front.wake(t);
                }
            }
        }
        pushes.touched.clear();
        active = front.take();
    }
    for (v, old) in undo.into_iter().rev() {
        values[v] = old;
    }
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three values on a path of two "triangles" (degenerate index triples), each asking its
    /// ends to differ by at most 1 (a gap over 3 counts as turned over); each push asks for
    /// half of what is missing, split over the free ends.
    fn chain(values: &mut [f64], free: [bool; 3], stall: Option<usize>) -> Outcome {
        let tris = [[0, 1, 1], [1, 2, 2]];
        run(&tris, values, (0.0, 10.0), stall, |t, v, p| {
            let (a, b) = (tris[t][0], tris[t][1]);
            let gap = v[b] - v[a];
            if gap.abs() <= 1.0 {
                return Verdict::default();
            }
            let need = 0.5 * (gap - gap.signum() * 0.99);
            let movable: Vec<usize> = [a, b].into_iter().filter(|&i| free[i]).collect();
            for &i in &movable {
                let s = if i == a { 1.0 } else { -1.0 };
                p.push(i, s * need / movable.len() as f64);
            }
            Verdict {
                violated: true,
                flipped: gap.abs() > 3.0,
                excess: gap.abs() - 1.0,
            }
        })
    }

    #[test]
    fn a_feasible_problem_settles_within_the_bounds() {
        let mut v = [0.0, 0.0, 1.8];
        let out = chain(&mut v, [false, true, false], Some(50));
        assert!(out.settled, "{out:?}");
        assert!(
            (v[1] - v[0]).abs() <= 1.0 && (v[2] - v[1]).abs() <= 1.0,
            "{v:?}"
        );
        assert_eq!((v[0], v[2]), (0.0, 1.8), "fixed values stay");
    }

    #[test]
    fn an_infeasible_problem_stops_on_the_stall_limit_at_the_best_state() {
        // 0 and 5 fixed, one free value between: gaps of 1 cannot both hold, but gaps of 3 can.
        let mut v = [0.0, 0.0, 5.0];
        let out = chain(&mut v, [false, true, false], Some(50));
        assert!(!out.settled);
        assert!(out.rounds < MAX_ROUNDS, "{out:?}");
        assert!(
            v[1] >= 2.0 && v[1] <= 3.0,
            "no gap over 3 in the best state: {v:?}"
        );
        let mut w = [0.0, 0.0, 5.0];
        let all = chain(&mut w, [false, true, false], None);
        assert_eq!(
            all.rounds, MAX_ROUNDS,
            "without a stall limit every round runs"
        );
    }

    #[test]
    fn the_best_state_is_restored_when_the_rounds_end_elsewhere() {
        // A poor push (always +1, whichever way the gap is) walks past the balance and on to
        // the top of the range; record each visited state's worst excess and check that the
        // rounds end on the least.
        let tris = [[0, 1, 1], [1, 2, 2]];
        let mut v = [0.0, 0.0, 5.0];
        let mut seen: Vec<(f64, f64)> = Vec::new();
        let out = run(&tris, &mut v, (0.0, 10.0), Some(21), |t, v, p| {
            let excess = |g: f64| (g.abs() - 1.0).max(0.0);
            if t == 0 {
                seen.push((v[1], excess(v[1] - v[0]).max(excess(v[2] - v[1]))));
            }
            let (a, b) = (tris[t][0], tris[t][1]);
            let gap = v[b] - v[a];
            if gap.abs() <= 1.0 {
                return Verdict::default();
            }
            p.push(1, 1.0);
            Verdict {
                violated: true,
                flipped: false,
                excess: excess(gap),
            }
        });
        assert!(!out.settled && out.rounds < MAX_ROUNDS, "{out:?}");
        let best = seen.iter().fold(
            (f64::NAN, f64::INFINITY),
            |b, s| if s.1 < b.1 { *s } else { b },
        );
        let last = seen.last().copied().unwrap_or_default();
        assert!(
            last.1 > best.1,
            "the rounds must end away from the best: {seen:?}"
        );
        assert_eq!(v[1], best.0, "{seen:?}");
    }

    #[test]
    fn values_stay_in_their_range() {
        let mut v = [0.0, 9.0, 0.0];
        let tris = [[0, 1, 2]];
        run(&tris, &mut v, (0.0, 1.0), None, |_, v, p| {
            if v[1] > 1.0 {
                p.push(1, -100.0);
                Verdict {
                    violated: true,
                    ..Verdict::default()
                }
            } else {
                Verdict::default()
            }
        });
        assert_eq!(v[1], 0.0);
    }
}
