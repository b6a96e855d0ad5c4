//! The per-grasp precomputed terms of the quasistatic maps.

use crate::grasp::Grasp;
use nalgebra::{Matrix3, Matrix6, Matrix6x3, Vector3, Vector6};
use std::sync::atomic::{AtomicU64, Ordering};

/// One kept contact of the current combination and where its force rows start.
#[derive(Clone, Copy, Debug)]
pub struct Kept {
    pub contact: usize,
    /// 1 (three world force components) or 2 (one scalar along the kept direction)
    pub state: u8,
    pub row: usize,
}

/// How a state-2 contact keeps its one force component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateTwoFrame {
    /// The contact normal (correct mechanics, default).
    Normal,
    /// World z, as SynGrasp does (`--compat syngrasp`, SPEC §3 step 2 quirk).
    SyngraspZ,
}

impl StateTwoFrame {
    pub const ALL: [StateTwoFrame; 2] = [StateTwoFrame::Normal, StateTwoFrame::SyngraspZ];

    /// The frame of `--compat syngrasp` (true) or of the correct mechanics (false).
    pub fn from_compat(compat: bool) -> Self {
        if compat {
            StateTwoFrame::SyngraspZ
        } else {
            StateTwoFrame::Normal
        }
    }

    /// The `--compat` value that selects it: `none` or `syngrasp`.
    pub fn compat_name(&self) -> &'static str {
        match self {
            StateTwoFrame::Normal => "none",
            StateTwoFrame::SyngraspZ => "syngrasp",
        }
    }
}

/// Source of the ids that bind a [`super::Workspace`] to the terms it serves.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// The per-grasp precomputed terms of the quasistatic maps (immutable once built).
pub struct GraspTerms<'g> {
    pub grasp: &'g Grasp,
    /// unique per construction: a workspace compares it with the id it was last bound to
    id: u64,
    /// Contact i's share of A for state 1 (index 2i) and state 2 (index 2i+1): 2nc 6x6 blocks.
    pub(super) a_share: Vec<Matrix6<f64>>,
    /// The same shares of B (2nc blocks of 6 x nq, row-major).
    pub(super) b_share: Vec<f64>,
    /// The same shares of C (2nc blocks of nq x nq, row-major).
    pub(super) c_share: Vec<f64>,
    /// G_i = [I; skew(p_i - o)], 6x3 per contact.
    pub(super) g: Vec<Matrix6x3<f64>>,
    /// `G_i v_i` (6 per contact) for the state-2 kept direction v_i.
    pub(super) g2: Vec<Vector6<f64>>,
    /// `v_iᵀ J_i` (nc x nq, row-major).
    pub(super) j2: Vec<f64>,
    /// (Kq S)ᵀ (nz x nq: one contiguous row per synergy).
    pub(super) kqs_t: Vec<f64>,
    /// Sᵀ (nz x nq).
    pub(super) s_t: Vec<f64>,
    /// The diagonal of Kq (nq) when Kq is diagonal.
    pub(super) kq_diag: Option<Vec<f64>>,
}

fn skew(d: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0)
}

impl<'g> GraspTerms<'g> {
    /// The terms of `grasp` with state-2 contacts keeping the component along `frame`.
    pub fn new(grasp: &'g Grasp, frame: StateTwoFrame) -> Self {
        let (nc, nq, nz) = (grasp.nc, grasp.nq, grasp.nz);
        let jac = &grasp.jacobian.data;
        let mut m = GraspTerms {
            grasp,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            a_share: Vec::with_capacity(2 * nc),
            b_share: vec![0.0; 2 * nc * 6 * nq],
            c_share: vec![0.0; 2 * nc * nq * nq],
            g: Vec::with_capacity(nc),
            g2: Vec::with_capacity(nc),
            j2: vec![0.0; nc * nq],
            kqs_t: vec![0.0; nz * nq],
            s_t: vec![0.0; nz * nq],
            kq_diag: None,
        };
        for i in 0..nc {
            let k = grasp.kc[i];
            let mut gi = Matrix6x3::zeros();
            gi.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
            gi.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&(grasp.points[i] - grasp.center)));
            let v = match frame {
                StateTwoFrame::Normal => grasp.normals[i],
                StateTwoFrame::SyngraspZ => Vector3::new(0.0, 0.0, 1.0),
            };
            let g2 = gi * v;
            let ji = |r: usize, q: usize| jac[(3 * i + r) * nq + q];
            for q in 0..nq {
                m.j2[i * nq + q] = (0..3).map(|r| v[r] * ji(r, q)).sum();
            }
            m.a_share.push(gi * gi.transpose() * k);
            m.a_share.push(g2 * g2.transpose() * k);
            let b1 = &mut m.b_share[(2 * i) * 6 * nq..(2 * i + 1) * 6 * nq];
            for r in 0..6 {
                for q in 0..nq {
                    b1[r * nq + q] = k * (0..3).map(|c| gi[(r, c)] * ji(c, q)).sum::<f64>();
                }
            }
            let b2 = &mut m.b_share[(2 * i + 1) * 6 * nq..(2 * i + 2) * 6 * nq];
            for r in 0..6 {
                for q in 0..nq {
                    b2[r * nq + q] = k * g2[r] * m.j2[i * nq + q];
                }
            }
            let c1 = &mut m.c_share[(2 * i) * nq * nq..(2 * i + 1) * nq * nq];
            for p in 0..nq {
                for q in 0..nq {
                    c1[p * nq + q] = k * (0..3).map(|c| ji(c, p) * ji(c, q)).sum::<f64>();
                }
            }
            let c2 = &mut m.c_share[(2 * i + 1) * nq * nq..(2 * i + 2) * nq * nq];
            for p in 0..nq {
                for q in 0..nq {
                    c2[p * nq + q] = k * m.j2[i * nq + p] * m.j2[i * nq + q];
                }
            }
            m.g.push(gi);
            m.g2.push(g2);
        }
        let (kq, s) = (&grasp.kq.data, &grasp.synergy.data);
        for p in 0..nq {
            for z in 0..nz {
                m.kqs_t[z * nq + p] = (0..nq).map(|q| kq[p * nq + q] * s[q * nz + z]).sum();
                m.s_t[z * nq + p] = s[p * nz + z];
            }
        }
        let diagonal = (0..nq).all(|p| (0..nq).all(|q| p == q || kq[p * nq + q] == 0.0));
        if diagonal {
            m.kq_diag = Some((0..nq).map(|p| kq[p * nq + p]).collect());
        }
        m
    }

    /// Contact i's shares of B (6 x nq) and C (nq x nq) in state s; None for a state that
    /// keeps nothing (3).
    #[inline]
    pub(super) fn bc_share(&self, i: usize, s: u8) -> Option<(&[f64], &[f64])> {
        let nq = self.grasp.nq;
        let (bs, cs) = (6 * nq, nq * nq);
        match s {
            1 | 2 => {
                let idx = 2 * i + (s as usize - 1);
                Some((&self.b_share[idx * bs..(idx + 1) * bs], &self.c_share[idx * cs..(idx + 1) * cs]))
            }
            _ => None,
        }
    }

    /// The id a [`super::Workspace`] is bound to.
    pub fn id(&self) -> u64 {
        self.id
    }
}
