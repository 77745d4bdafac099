//! The one place the plant tells the pile couplings apart: what an `Engagement`
//! contributes to this step's loads, whether the pile gives resistance laws (the
//! reduced pile), a reaction it measured (the rock pile), or both (the multiscale
//! pile).

use crate::pile::{Coupling, Engagement, ResistanceLaws, Wrench};

/// The pile's part in one step's loads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PileCoupling {
    /// True when the penetration reaction and the curl force come from the laws
    /// (the plant tracks them); false when the measured wrench carries them.
    pub laws: bool,
    /// Greatest resistance to curl the plant may mobilise at the lip [N] (0 unless laws).
    pub curl_limit: f64,
    /// Rate resistance to curl at the lip while in the pile [N s/m].
    pub curl_damping: f64,
    /// The measured reaction on the bucket (zero unless measured).
    pub measured: Wrench,
    /// Static resistance of the pile to forward motion of the machine [N].
    pub pile_static: f64,
    /// Rate resistance of the pile to forward motion [N s/m].
    pub pile_damping: f64,
}

impl PileCoupling {
    fn laws(eng: &Engagement, l: &ResistanceLaws) -> Self {
        let engaged = |v: f64| if eng.in_pile { v } else { 0.0 };
        PileCoupling {
            laws: true,
            curl_limit: engaged(l.curl_resistance_n),
            curl_damping: engaged(l.curl_damping),
            measured: Wrench::default(),
            pile_static: engaged(l.penetration_resistance_n),
            pile_damping: engaged(l.penetration_damping),
        }
    }

    /// What `eng` contributes.
    #[inline]
    pub fn of(eng: &Engagement) -> Self {
        match eng.coupling {
            Coupling::Laws(l) => Self::laws(eng, &l),
            // Laws for the continuum, and the fragments' reaction on top of them: its
            // rearward part adds to the static resistance to forward motion.
            Coupling::Combined(l, w) => {
                let laws = Self::laws(eng, &l);
                PileCoupling { measured: w, pile_static: laws.pile_static + (-w.force.x).max(0.0), ..laws }
            }
            // A measured reaction resists forward motion with its rearward part.
            Coupling::Measured(w) => PileCoupling {
                laws: false,
                curl_limit: 0.0,
                curl_damping: 0.0,
                measured: w,
                pile_static: (-w.force.x).max(0.0),
                pile_damping: 0.0,
            },
        }
    }
}
