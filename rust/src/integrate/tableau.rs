//! Butcher tableaux as data: the classical RK4 (the paper's method), and two embedded pairs of
//! higher order with their continuous extensions, Dormand–Prince 5(4) and DOP853.

/// An explicit Runge–Kutta method: `c`, the strictly lower triangle of `a` row by row, and `b`;
/// optionally an embedded companion for the error estimate and a continuous extension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    /// Name, for reports.
    pub name: &'static str,
    /// Nodes c_i.
    pub c: &'static [f64],
    /// Rows of the coefficient matrix a_ij, j < i (row 0 is empty).
    pub a: &'static [&'static [f64]],
    /// Weights b_i.
    pub b: &'static [f64],
    /// Order of the method (for step-size control and Richardson extrapolation).
    pub order: u32,
    /// Weights of an embedded companion over the stages and, last, the FSAL stage
    /// f(t + h, y₁) (which the step computes anyway for dense output and the next step).
    pub b_hat: Option<&'static [f64]>,
    /// Order of the error estimate's leading term minus one: the step-size exponent is
    /// 1/(order_hat + 1). For a plain companion, its order.
    pub order_hat: u32,
    /// A second, lower-order companion (same layout as `b_hat`) whose estimate scales the first
    /// one (DOP853, Hairer–Nørsett–Wanner I §II.10): err = e²/√(e² + 0.01·ê²), with e from
    /// `b_hat` and ê from `b_low`.
    pub b_low: Option<&'static [f64]>,
    /// The method's own continuous extension (`None`: the integrator's Hermite interpolants).
    pub dense: Option<ContinuousExtension>,
}

/// A continuous extension: the solution inside a step from its stages, the FSAL stage and
/// `c.len()` extra stages, as coefficient vectors `Fₖ = h·Σⱼ dₖⱼ·kⱼ` of an [`Interpolant`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousExtension {
    /// Order of the interpolant (its error inside a step is O(h^(order+1))).
    pub order: u32,
    /// Nodes of the extra stages.
    pub c: &'static [f64],
    /// Rows of the extra stages over the stages, the FSAL stage and the earlier extra stages.
    pub a: &'static [&'static [f64]],
    /// Rows dₖ over the stages, the FSAL stage and the extra stages.
    pub d: &'static [&'static [f64]],
    /// How the coefficient vectors make the interpolant.
    pub form: Interpolant,
}

/// Which interpolant a step's dense output is (`θ = (t − t₀)/h`, Δy = y₁ − y₀).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Interpolant {
    /// Hermite of the end values and slopes, and of the midpoint's after step doubling (RK4).
    #[default]
    Hermite,
    /// y₀ + θ(F₀ + θ(F₁ + θ(F₂ + …))), the `d` rows giving F₀, F₁, … (Dormand–Prince 5(4)).
    Power,
    /// DOP853's: y₀ + θ(F₀ + (1−θ)(F₁ + θ(F₂ + (1−θ)(F₃ + …)))) with F₀ = Δy,
    /// F₁ = h·f₀ − Δy, F₂ = 2Δy − h(f₀ + f₁) and the `d` rows giving F₃, F₄, ….
    Alternating,
}

/// The classical fourth-order Runge–Kutta method (the paper's integrator).
pub const RK4: Tableau = Tableau {
    name: "classical RK4",
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    order: 4,
    // Third-order companion b̂ = (1/6, 1/3, 1/3, 0, 1/6): it satisfies the four order-3
    // conditions with the FSAL stage (c₅ = 1, a₅ⱼ = bⱼ) and fails Σb̂ᵢ(Ac²)ᵢ = 1/12, so
    // y₁ − ŷ₁ = (h/6)(k₄ − k₅) = O(h⁴) estimates the local error at 4 evaluations a step.
    b_hat: Some(&[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 0.0, 1.0 / 6.0]),
    order_hat: 3,
    b_low: None,
    dense: None,
};

/// Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer–Nørsett–Wanner I §II.5, `DOPRI5`):
/// fifth-order solution, fourth-order companion with the FSAL stage, 6 new evaluations a step;
/// the continuous extension is Shampine's fourth-order one (1986, as in SciPy's `RK45`), from
/// the seven stages without extra evaluations.
pub const DP54: Tableau = Tableau {
    name: "Dormand–Prince 5(4)",
    c: &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0],
    a: &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
    ],
    b: &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    order: 5,
    b_hat: Some(&[
        5179.0 / 57600.0,
        0.0,
        7571.0 / 16695.0,
        393.0 / 640.0,
        -92097.0 / 339200.0,
        187.0 / 2100.0,
        1.0 / 40.0,
    ]),
    order_hat: 4,
    b_low: None,
    dense: Some(ContinuousExtension {
        order: 4,
        c: &[],
        a: &[],
        // Shampine's coefficients of θ, θ², θ³, θ⁴ over the seven stages.
        d: DP_P,
        form: Interpolant::Power,
    }),
};

/// DOP853 (Hairer–Nørsett–Wanner I §II.10; the coefficients of Hairer's `dop853.f`, as in SciPy):
/// eighth order in 12 stages (FSAL: 12 new evaluations a step), the error estimated by a
/// fifth-order companion scaled by a third-order one (`b_low`), which behaves as O(h⁸); the
/// seventh-order continuous extension needs three extra evaluations in each step whose dense
/// output is used.
pub const DOP853: Tableau = Tableau {
    name: "DOP853",
    c: DOP_C,
    a: DOP_A,
    b: DOP_B,
    order: 8,
    // b̂ = b − e with Hairer's e (er1…er12), so y₁ − ŷ₁ = h·Σ eᵢkᵢ = O(h⁶).
    b_hat: Some(DOP_BHAT),
    order_hat: 7,
    // Hairer's bhh1..bhh3: a third-order companion.
    b_low: Some(DOP_BLOW),
    dense: Some(ContinuousExtension {
        order: 7,
        c: DOP_CX,
        a: DOP_AX,
        d: DOP_D,
        form: Interpolant::Alternating,
    }),
};

const DP_P: &[&[f64]] = &[
    &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    &[
        -2.8535800653862835,
        0.0,
        4.023133379230305,
        -3.7324019615885042,
        2.5548038301849423,
        -1.3744241142186024,
        1.3824689317781436,
    ],
    &[
        3.0717434641059005,
        0.0,
        -6.249321565289,
        10.068970589843675,
        -6.399112377351017,
        3.272657752246729,
        -3.764937863556287,
    ],
    &[
        -1.1270175653862835,
        0.0,
        2.675424484351598,
        -5.685526961588504,
        3.5219323679207912,
        -1.7672812570757455,
        2.382468931778144,
    ],
];

const DOP_C: &[f64] = &[
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
];

const DOP_A: &[&[f64]] = &[
    &[],
    &[0.05260015195876773],
    &[0.0197250569845379, 0.0591751709536137],
    &[0.02958758547680685, 0.0, 0.08876275643042054],
    &[
        0.2413651341592667,
        0.0,
        -0.8845494793282861,
        0.924834003261792,
    ],
    &[
        0.037037037037037035,
        0.0,
        0.0,
        0.17082860872947386,
        0.12546768756682242,
    ],
    &[
        0.037109375,
        0.0,
        0.0,
        0.17025221101954405,
        0.06021653898045596,
        -0.017578125,
    ],
    &[
        0.03709200011850479,
        0.0,
        0.0,
        0.17038392571223998,
        0.10726203044637328,
        -0.015319437748624402,
        0.008273789163814023,
    ],
    &[
        0.6241109587160757,
        0.0,
        0.0,
        -3.3608926294469414,
        -0.868219346841726,
        27.59209969944671,
        20.154067550477894,
        -43.48988418106996,
    ],
    &[
        0.47766253643826434,
        0.0,
        0.0,
        -2.4881146199716677,
        -0.590290826836843,
        21.230051448181193,
        15.279233632882423,
        -33.28821096898486,
        -0.020331201708508627,
    ],
    &[
        -0.9371424300859873,
        0.0,
        0.0,
        5.186372428844064,
        1.0914373489967295,
        -8.149787010746927,
        -18.52006565999696,
        22.739487099350505,
        2.4936055526796523,
        -3.0467644718982196,
    ],
    &[
        2.273310147516538,
        0.0,
        0.0,
        -10.53449546673725,
        -2.0008720582248625,
        -17.9589318631188,
        27.94888452941996,
        -2.8589982771350235,
        -8.87285693353063,
        12.360567175794303,
        0.6433927460157636,
    ],
];

const DOP_B: &[f64] = &[
    0.054293734116568765,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    0.3111643669578199,
    -0.1521609496625161,
    0.20136540080403034,
    0.04471061572777259,
];

const DOP_BHAT: &[f64] = &[
    0.04117368912237389,
    0.0,
    0.0,
    0.0,
    0.0,
    5.675469339128614,
    2.3872768489717506,
    -7.465581142465571,
    0.6614932157077935,
    -0.48634006837553356,
    0.11944219431891463,
    0.06706592359165889,
    0.0,
];

const DOP_BLOW: &[f64] = &[
    0.2440944881889764,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.7338466882816118,
    0.0,
    0.0,
    0.022058823529411766,
    0.0,
];

const DOP_CX: &[f64] = &[0.1, 0.2, 0.7777777777777778];

const DOP_AX: &[&[f64]] = &[
    &[
        0.056167502283047954,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.25350021021662483,
        -0.2462390374708025,
        -0.12419142326381637,
        0.15329179827876568,
        0.00820105229563469,
        0.007567897660545699,
        -0.008298,
    ],
    &[
        0.03183464816350214,
        0.0,
        0.0,
        0.0,
        0.0,
        0.028300909672366776,
        0.053541988307438566,
        -0.05492374857139099,
        0.0,
        0.0,
        -0.00010834732869724932,
        0.0003825710908356584,
        -0.00034046500868740456,
        0.1413124436746325,
    ],
    &[
        -0.42889630158379194,
        0.0,
        0.0,
        0.0,
        0.0,
        -4.697621415361164,
        7.683421196062599,
        4.06898981839711,
        0.3567271874552811,
        0.0,
        0.0,
        0.0,
        -0.0013990241651590145,
        2.9475147891527724,
        -9.15095847217987,
    ],
];

const DOP_D: &[&[f64]] = &[
    &[
        -8.428938276109013,
        0.0,
        0.0,
        0.0,
        0.0,
        0.5667149535193777,
        -3.0689499459498917,
        2.38466765651207,
        2.117034582445028,
        -0.871391583777973,
        2.2404374302607883,
        0.6315787787694688,
        -0.08899033645133331,
        18.148505520854727,
        -9.194632392478356,
        -4.436036387594894,
    ],
    &[
        10.427508642579134,
        0.0,
        0.0,
        0.0,
        0.0,
        242.28349177525817,
        165.20045171727028,
        -374.5467547226902,
        -22.113666853125306,
        7.733432668472264,
        -30.674084731089398,
        -9.332130526430229,
        15.697238121770845,
        -31.139403219565178,
        -9.35292435884448,
        35.81684148639408,
    ],
    &[
        19.985053242002433,
        0.0,
        0.0,
        0.0,
        0.0,
        -387.0373087493518,
        -189.17813819516758,
        527.8081592054236,
        -11.57390253995963,
        6.8812326946963,
        -1.0006050966910838,
        0.7777137798053443,
        -2.778205752353508,
        -60.19669523126412,
        84.32040550667716,
        11.99229113618279,
    ],
    &[
        -25.69393346270375,
        0.0,
        0.0,
        0.0,
        0.0,
        -154.18974869023643,
        -231.5293791760455,
        357.6391179106141,
        93.40532418362432,
        -37.45832313645163,
        104.0996495089623,
        29.8402934266605,
        -43.53345659001114,
        96.32455395918828,
        -39.17726167561544,
        -149.72683625798564,
    ],
];

impl Tableau {
    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σᵢ wᵢ·gᵢ over the stages (and, for a companion one longer, the FSAL stage with c = 1).
    fn dot(w: &[f64], g: &[f64]) -> f64 {
        w.iter().zip(g).map(|(a, b)| a * b).sum()
    }

    /// The order conditions up to order 4 (Butcher; Hairer–Nørsett–Wanner I §II.2) for the
    /// weights `w` over the stages of `t`, the FSAL stage appended when `w` is one longer
    /// (its row of a is b).
    fn conditions(t: &Tableau, w: &[f64]) -> Vec<(&'static str, f64, f64)> {
        let mut c = t.c.to_vec();
        let mut a: Vec<Vec<f64>> = t.a.iter().map(|r| r.to_vec()).collect();
        if w.len() == t.stages() + 1 {
            c.push(1.0);
            a.push(t.b.to_vec());
        }
        let s = c.len();
        let row = |i: usize, v: &[f64]| (0..a[i].len()).map(|j| a[i][j] * v[j]).sum::<f64>();
        let c2: Vec<f64> = c.iter().map(|x| x * x).collect();
        let ac: Vec<f64> = (0..s).map(|i| row(i, &c)).collect();
        let ac2: Vec<f64> = (0..s).map(|i| row(i, &c2)).collect();
        let aac: Vec<f64> = (0..s).map(|i| row(i, &ac)).collect();
        let cac: Vec<f64> = (0..s).map(|i| c[i] * ac[i]).collect();
        let c3: Vec<f64> = c.iter().map(|x| x * x * x).collect();
        vec![
            ("Σb = 1", w.iter().sum(), 1.0),
            ("Σbc = 1/2", dot(w, &c), 0.5),
            ("Σbc² = 1/3", dot(w, &c2), 1.0 / 3.0),
            ("ΣbAc = 1/6", dot(w, &ac), 1.0 / 6.0),
            ("Σbc³ = 1/4", dot(w, &c3), 0.25),
            ("ΣbcAc = 1/8", dot(w, &cac), 0.125),
            ("ΣbAc² = 1/12", dot(w, &ac2), 1.0 / 12.0),
            ("ΣbAAc = 1/24", dot(w, &aac), 1.0 / 24.0),
        ]
    }

    #[test]
    fn rows_sum_to_the_nodes() {
        for t in [RK4, DP54, DOP853] {
            assert_eq!(t.a.len(), t.stages(), "{}", t.name);
            for (i, row) in t.a.iter().enumerate() {
                let sum: f64 = row.iter().sum();
                assert!(
                    (sum - t.c[i]).abs() < 1e-14,
                    "{} row {i}: {sum} vs {}",
                    t.name,
                    t.c[i]
                );
            }
            if let Some(ext) = t.dense {
                for (e, row) in ext.a.iter().enumerate() {
                    assert_eq!(row.len(), t.stages() + 1 + e, "{} extra stage {e}", t.name);
                    let sum: f64 = row.iter().sum();
                    assert!((sum - ext.c[e]).abs() < 1e-14, "{} extra {e}", t.name);
                }
                for row in ext.d {
                    assert_eq!(row.len(), t.stages() + 1 + ext.c.len(), "{}", t.name);
                }
            }
        }
    }

    /// Every method and companion satisfies the conditions up to order 4 (RK4's companion up
    /// to 3 and fails the fourth-order ones); the higher orders are measured by convergence
    /// (`integrate::tests::methods_converge_with_their_orders`).
    #[test]
    fn order_conditions_up_to_four() {
        for (t, w, order) in [
            (RK4, RK4.b, 4),
            (RK4, RK4.b_hat.unwrap(), 3),
            (DP54, DP54.b, 4),
            (DP54, DP54.b_hat.unwrap(), 4),
            (DOP853, DOP853.b, 4),
            (DOP853, DOP853.b_hat.unwrap(), 4),
            (DOP853, DOP853.b_low.unwrap(), 3),
        ] {
            for (k, (name, got, want)) in conditions(&t, w).into_iter().enumerate() {
                // Conditions 0..4 are orders 1–3, the rest order 4.
                let holds = (got - want).abs() < 1e-13;
                let needed = if k < 4 { 3 } else { 4 };
                if needed <= order {
                    assert!(holds, "{} weights of order {order}: {name}: {got}", t.name);
                }
            }
        }
        // RK4's companion is exactly third order: Σb̂Ac² = 1/12 fails.
        let c = conditions(&RK4, RK4.b_hat.unwrap());
        assert!((c[6].1 - c[6].2).abs() > 1e-3);
    }
}
