#![cfg(test)]
#![allow(dead_code, clippy::all)]
use nalgebra::{DMatrix, DVector};

pub const Q0X: [f64; 3] = [-1.3745175485958459, 1.4110065257268727, 1.4103610769522588];
pub const Q0Y: [f64; 3] = [-0.061951502531297616, 0.0427811889563836, 0.06269613663931556];
pub const Q0Z: [f64; 3] = [-0.06553438750489125, -0.012516032760128805, 0.010197662076807001];
pub const DB: [f64; 9] = [-0.2700411582743953, 0.013686931219170093, 0.03225132862633501, -0.3921225899757519, -0.191528599024778, 0.09192018019998259, 0.6800625791562867, -0.07008697589070285, -0.26160325539971774];

pub struct Prob { pub ns: usize, pub b: f64, pub ath: f64, pub k: [[f64;3];3], pub base: Vec<[f64;3]> }

pub fn fac(b: f64, q: &[f64]) -> f64 { 1.0 / (1.0 - (q[0]*q[0]+q[1]*q[1]+q[2]*q[2]) / b) }

impl Prob {
    pub fn new(b: f64, wi: f64, dt: f64, q0: &[[f64;3]], db: &[f64]) -> Prob {
        let ns = q0.len();
        let a = 0.25*dt; let th = 1.0;
        let mut kap = [[0.0;3];3]; kap[0][1] = wi;
        let f0: Vec<[f64;3]> = q0.iter().map(|q| { let f = fac(b, q); [f*q[0], f*q[1], f*q[2]] }).collect();
        let base = (0..ns).map(|i| {
            let mut r = [0.0;3];
            for c in 0..3 {
                let kq: f64 = (0..3).map(|j| kap[c][j]*q0[i][j]).sum();
                let mut af = 2.0*f0[i][c]; if i>0 {af -= f0[i-1][c];} if i+1<ns {af -= f0[i+1][c];}
                r[c] = q0[i][c] + 0.5*dt*kq - (1.0-th)*a*af + db[3*i+c];
            }
            r
        }).collect();
        let mut k = [[0.0;3];3]; for i in 0..3 { for j in 0..3 { k[i][j] = 0.5*dt*kap[i][j]; } }
        Prob { ns, b, ath: a*th, k, base }
    }
    /// R(Q) with K scaled by t
    pub fn res(&self, t: f64, q: &DVector<f64>) -> Option<DVector<f64>> {
        let ns = self.ns;
        let mut f = vec![[0.0;3]; ns];
        for i in 0..ns { let qi = [q[3*i], q[3*i+1], q[3*i+2]]; let q2 = qi[0]*qi[0]+qi[1]*qi[1]+qi[2]*qi[2]; if q2 >= self.b { return None; } let fi = 1.0/(1.0-q2/self.b); f[i] = [fi*qi[0], fi*qi[1], fi*qi[2]]; }
        let mut r = DVector::zeros(3*ns);
        for i in 0..ns { for c in 0..3 {
            let kq: f64 = (0..3).map(|j| t*self.k[c][j]*q[3*i+j]).sum();
            let mut af = 2.0*f[i][c]; if i>0 {af -= f[i-1][c];} if i+1<ns {af -= f[i+1][c];}
            r[3*i+c] = q[3*i+c] - kq + self.ath*af - self.base[i][c];
        }}
        Some(r)
    }
    pub fn jac(&self, t: f64, q: &DVector<f64>) -> DMatrix<f64> {
        let ns = self.ns; let b = self.b;
        let mut j = DMatrix::zeros(3*ns, 3*ns);
        for i in 0..ns {
            let qi = [q[3*i], q[3*i+1], q[3*i+2]]; let q2 = qi[0]*qi[0]+qi[1]*qi[1]+qi[2]*qi[2];
            let f = 1.0/(1.0-q2/b);
            let mut jf = [[0.0;3];3];
            for a in 0..3 { for c in 0..3 { jf[a][c] = 2.0*f*f/b*qi[a]*qi[c] + if a==c {f} else {0.0}; }}
            for a in 0..3 { for c in 0..3 {
                j[(3*i+a, 3*i+c)] += (if a==c {1.0} else {0.0}) - t*self.k[a][c] + 2.0*self.ath*jf[a][c];
                if i>0 { j[(3*(i-1)+a, 3*i+c)] -= self.ath*jf[a][c]; }
                if i+1<ns { j[(3*(i+1)+a, 3*i+c)] -= self.ath*jf[a][c]; }
            }}
        }
        j
    }
    /// Newton in Q with backtracking keeping |Q|<sqrt b; returns (q, iters, |R|)
    pub fn newton_q(&self, t: f64, q0: &DVector<f64>, tol: f64, verbose: bool) -> (DVector<f64>, usize, f64) {
        let mut q = q0.clone();
        let mut r = self.res(t, &q).unwrap();
        for it in 0..200 {
            let rn = r.norm();
            if verbose { let sv = self.jac(t,&q).singular_values(); println!("  it {it} |R| {rn:.3e} smin {:.3e} smax {:.3e}", sv.min(), sv.max()); }
            if rn <= tol { return (q, it, rn); }
            let j = self.jac(t, &q);
            let Some(d) = j.lu().solve(&(-&r)) else { return (q, it, rn); };
            let mut al = 1.0; let mut ok = false;
            for _ in 0..60 {
                let qt = &q + al*&d;
                if let Some(rt) = self.res(t, &qt) { if rt.norm() <= (1.0-1e-4*al)*rn { q = qt; r = rt; ok = true; break; } }
                al *= 0.5;
            }
            if !ok { return (q, it, rn); }
        }
        let rn = r.norm(); (q, 200, rn)
    }
}

pub fn qn() -> DVector<f64> { DVector::from_fn(9, |k, _| { let i = k/3; match k%3 {0=>Q0X[i],1=>Q0Y[i],_=>Q0Z[i]} }) }

#[test]
#[ignore]
fn explore_failing_chain() {
    let q0: Vec<[f64;3]> = (0..3).map(|i| [Q0X[i], Q0Y[i], Q0Z[i]]).collect();
    let p = Prob::new(2.0, 1000.0, 0.1, &q0, &DB);
    println!("base {:?}", p.base);
    println!("Newton in Q from Q^n, t=1:");
    let (q, it, rn) = p.newton_q(1.0, &qn(), 1e-10, true);
    println!(" -> it {it} |R| {rn:e} q {:?}", q.as_slice());
    // continuation in t
    println!("continuation in K:");
    let n = 100;
    let (mut q, _, rn) = p.newton_q(0.0, &qn(), 1e-12, false);
    println!(" t=0 |R| {rn:e} q {:?}", q.as_slice());
    for s in 1..=n {
        let t = s as f64 / n as f64;
        let (qq, it, rn) = p.newton_q(t, &q, 1e-12, false);
        let sv = p.jac(t, &qq).singular_values();
        let det = p.jac(t, &qq).determinant();
        println!(" t={t:.2} it {it} |R| {rn:.2e} smin {:.3e} det {det:.3e} q0 {:.5} {:.5} q1 {:.5} {:.5} q2 {:.5} {:.5}", sv.min(), qq[0], qq[1], qq[3], qq[4], qq[6], qq[7]);
        q = qq;
    }
}

#[test]
#[ignore]
fn explore_past_one() {
    let q0: Vec<[f64;3]> = (0..3).map(|i| [Q0X[i], Q0Y[i], Q0Z[i]]).collect();
    let p = Prob::new(2.0, 1000.0, 0.1, &q0, &DB);
    let (mut q, _, _) = p.newton_q(0.0, &qn(), 1e-12, false);
    let n = 200;
    for s in 1..=n {
        let t = 1.2 * s as f64 / n as f64;
        let (qq, it, rn) = p.newton_q(t, &q, 1e-12, false);
        if s % 4 == 0 || t > 0.97 {
            let sv = p.jac(t, &qq).singular_values();
            let det = p.jac(t, &qq).determinant();
            println!(" t={t:.3} it {it} |R| {rn:.2e} smin {:.3e} det {det:.3e} q2 {:.5} {:.5} f {:.3e} {:.3e} {:.3e}", sv.min(), qq[6], qq[7], fac(2.0, &qq.as_slice()[0..3]), fac(2.0, &qq.as_slice()[3..6]), fac(2.0, &qq.as_slice()[6..9]));
        }
        q = qq;
    }
}

pub fn path(q0x: [f64;3], q0y: [f64;3], q0z: [f64;3], db: [f64;9], tmax: f64, n: usize, every: usize) {
    let q0: Vec<[f64;3]> = (0..3).map(|i| [q0x[i], q0y[i], q0z[i]]).collect();
    let p = Prob::new(2.0, 1000.0, 0.1, &q0, &db);
    let qv = DVector::from_fn(9, |k, _| q0[k/3][k%3]);
    let (mut q, _, _) = p.newton_q(0.0, &qv, 1e-12, false);
    for s in 1..=n {
        let t = tmax * s as f64 / n as f64;
        let (qq, it, rn) = p.newton_q(t, &q, 1e-12, false);
        if s % every == 0 || rn > 1e-10 {
            let det = p.jac(t, &qq).determinant();
            let sv = p.jac(t, &qq).singular_values();
            println!(" t={t:.4} it {it} |R| {rn:.2e} smin {:.3e} det {det:.3e} q {:.4} {:.4} | {:.4} {:.4} | {:.4} {:.4}", sv.min(), qq[0], qq[1], qq[3], qq[4], qq[6], qq[7]);
        }
        if rn > 1e-8 { println!("lost the path"); break; }
        q = qq;
    }
}

#[test]
#[ignore]
fn explore_chain2() {
    path([-1.4094894577045523, -1.4106727949884712, -1.409178542230755],
    [-0.05819913597855905, -0.03626980909319738, -0.04806552139006139],
    [-0.014981417444537275, -0.016417143867431653, 0.004767375325734729],
    [-0.09109508462122312, 0.4376430434723975, 0.039031649081947006, -0.018431328917734288, 0.06747723492923993, 0.04967494374390821, 0.2862647234161545, -0.14544498198848763, -0.14636968169949213], 1.0, 2000, 50);
}

pub fn run_cont(q0x: [f64;3], q0y: [f64;3], q0z: [f64;3], db: [f64;9]) -> Option<u32> {
    use crate::polymer::{ChainIntegrator, Scheme, Spring};
    let q0: Vec<[f64;3]> = (0..3).map(|i| [q0x[i], q0y[i], q0z[i]]).collect();
    let p = Prob::new(2.0, 1000.0, 0.1, &q0, &db);
    let integ = ChainIntegrator::new(Spring::Fene { b: 2.0 }, 4, Scheme::SemiImplicit);
    let mut k = [[0.0;3];3]; k[0][1] = 1000.0;
    let scale = q0.iter().map(|q| q[0]*q[0]+q[1]*q[1]+q[2]*q[2]).sum::<f64>().sqrt().max(1.0);
    let mut q = q0.clone();
    let mut w = super::newton::NewtonWork::default();
    let r = integ.chain_continuation(0.1, &k, 2.0, &p.base, &mut q, scale, &mut w);
    println!("continuation: {r:?} q {q:?}");
    r
}

#[test]
#[ignore]
fn explore_chain3() {
    let a = ([1.3931581780348448, 1.401627950039519, 1.4040463809189636],
    [0.07172392344814185, 0.06801851659957685, 0.08309997752263946],
    [-0.11129565897734844, -0.037939200704946316, -0.03991559480217619],
    [0.3519225173925104, -0.14730060446862098, 0.03140580718420249, -0.011338532531152579, -0.23039670529435888, -0.08153622379095625, 0.02532763208968386, -0.15888890018421964, -0.16324489048674914]);
    path(a.0, a.1, a.2, a.3, 1.0, 1000, 50);
    run_cont(a.0, a.1, a.2, a.3);
}

fn time_setting(b: f64, beads: usize, wi: f64, dt: f64, nf: usize, warm: u64, steps: u64) {
    use crate::polymer::{ChainIntegrator, ConfigFields, NoiseTable, Scheme, Spring};
    let sp = Spring::Fene { b };
    let integ = ChainIntegrator::new(sp, beads, Scheme::SemiImplicit);
    let mut fields = ConfigFields::equilibrium(1, nf, &integ.chain, &sp, 1);
    let mut noise = NoiseTable::new(nf, &integ.chain);
    let mut k = [[0.0;3];3]; k[0][1] = wi;
    let ctx = integ.context(&k, &k, dt, 0, 0).unwrap();
    for n in 0..warm { noise.fill(1, n, dt, &integ.chain); integ.advance(&mut fields, std::slice::from_ref(&ctx), &noise, n).unwrap(); }

    let t0 = std::time::Instant::now();
    let mut st = super::SweepStats::default();
    for n in warm..warm+steps { noise.fill(1, n, dt, &integ.chain); st = st.merge(integ.advance(&mut fields, std::slice::from_ref(&ctx), &noise, n).unwrap()); }
    let el = t0.elapsed().as_secs_f64();
    println!("b={b} M={beads} Wi={wi} dt={dt}: {:.3e} spring-updates/s, {:.2} us/chain-step, mean sweeps {:.3}", (nf*(beads-1)) as f64 * steps as f64 / el, el / (nf as f64 * steps as f64) * 1e6, st.mean());

}

#[test]
#[ignore]
fn time_settings() {
    time_setting(2.0, 4, 1000.0, 0.1, 1000, 60, 60);
    time_setting(10.0, 4, 1.0, 0.5, 2000, 20, 50);
    time_setting(10.0, 4, 1.0, 0.1, 2000, 20, 50);
    time_setting(50.0, 10, 1.0, 1e-3, 2000, 20, 50);
    time_setting(50.0, 10, 10.0, 0.01, 2000, 20, 50);
}

#[test]
#[ignore]
fn explore_chain4() {
    let a = ([-0.5831132298527146, 1.3910397505897165, 1.3851482177492527],
    [-0.0041478920922982925, 0.11744502410396986, 0.10779912338217269],
    [-0.27227073870428653, 0.1136443154072174, -0.13716263761463787],
    [0.15622634668507462, 0.7394316653347485, 0.07051773112350003, 0.24761835566624962, -0.7621238259804171, -0.2540579086203057, -0.16299238956478998, -0.2209076086093607, 0.32828254748953]);
    path(a.0, a.1, a.2, a.3, 1.0, 1000, 50);
    run_cont(a.0, a.1, a.2, a.3);
}

#[test]
#[ignore]
fn explore_all_cont() {
    let chains = [
    (Q0X, Q0Y, Q0Z, DB),
    ([-1.4094894577045523, -1.4106727949884712, -1.409178542230755],
    [-0.05819913597855905, -0.03626980909319738, -0.04806552139006139],
    [-0.014981417444537275, -0.016417143867431653, 0.004767375325734729],
    [-0.09109508462122312, 0.4376430434723975, 0.039031649081947006, -0.018431328917734288, 0.06747723492923993, 0.04967494374390821, 0.2862647234161545, -0.14544498198848763, -0.14636968169949213]),
    ([1.3931581780348448, 1.401627950039519, 1.4040463809189636],
    [0.07172392344814185, 0.06801851659957685, 0.08309997752263946],
    [-0.11129565897734844, -0.037939200704946316, -0.03991559480217619],
    [0.3519225173925104, -0.14730060446862098, 0.03140580718420249, -0.011338532531152579, -0.23039670529435888, -0.08153622379095625, 0.02532763208968386, -0.15888890018421964, -0.16324489048674914]),
    ([-0.5831132298527146, 1.3910397505897165, 1.3851482177492527],
    [-0.0041478920922982925, 0.11744502410396986, 0.10779912338217269],
    [-0.27227073870428653, 0.1136443154072174, -0.13716263761463787],
    [0.15622634668507462, 0.7394316653347485, 0.07051773112350003, 0.24761835566624962, -0.7621238259804171, -0.2540579086203057, -0.16299238956478998, -0.2209076086093607, 0.32828254748953]),
    ];
    for c in chains { run_cont(c.0, c.1, c.2, c.3); }
}
