#!/usr/bin/env python3
"""Independent finite-element reference for the drag on a confined cylinder.

Geometry (units R = 1, eta0 = 1, U = 1): cylinder of radius 1 centred between
no-slip walls at y = +-H, H = 2 (blockage R/H = 0.5).

Set-ups
  isolated : channel x in [-X, X] (X = 20), parabolic inflow with mean U = 1 at
             x = -X, outflow at x = +X with v = 0 and u free (sigma_xx = 0).
  periodic : cell x in [-L/2, L/2], periodic in x (DOFs on x = +L/2 identified
             with those on x = -L/2), driven by a uniform body force density
             G = rho*g_x, which is an unknown Lagrange multiplier of the flux
             constraint (1/L) int_Omega u_x dA = 2 H U = 4.

Discretisation: Taylor-Hood P2-P1 on a quadratic (isoparametric) triangle
mesh (gmsh mesh, mid-edge nodes of cylinder facets projected onto the
circle), symmetric-gradient viscous form 2 eta D(u):D(v), convective term
rho (u.grad)u.v, steady Navier-Stokes by Newton's method (started from the
Stokes solution), sparse direct solves (SuperLU).

Drag, per unit length, K = F_x / (eta0 U):
  K_volume  : F_x = -r(w), r the momentum residual (weak form, without
              Dirichlet conditions) tested with w = e_x on the cylinder-boundary
              DOFs and 0 elsewhere (equivalently minus the sum of the residual
              entries of the x-velocity DOFs on the cylinder) - superconvergent.
  K_surface : F_x = int_cyl (sigma n_c)_x ds, n_c the outward cylinder normal.
Periodic cell check: G*A_fluid = F_x(cylinder) + F_x(walls) + C, where
C = int rho (u.grad u)_x dA (zero for the exact solution).

Run:  python3 drag_fem.py            (all cases, 4 mesh levels)
      python3 drag_fem.py --levels 3 --quick
"""
import argparse
import csv
import os
import sys
import time

import numpy as np
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import skfem
from skfem import (MeshTri1, MeshTri2, ElementTriP2, ElementTriP1,
                   ElementVector, Basis, FacetBasis, BilinearForm,
                   LinearForm, Functional, asm)
from skfem.helpers import dot, ddot, sym_grad, div, grad

import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))
H = 2.0          # half channel width
RCYL = 1.0
ETA = 1.0
UMEAN = 1.0
INTORDER = 5


# ----------------------------------------------------------------------------
# mesh
# ----------------------------------------------------------------------------
def make_mesh(xmin, xmax, h_cyl, h_far, periodic, d_grow=2.0):
    """Quadratic triangle mesh of [xmin,xmax]x[-H,H] minus the unit disc.

    Size field: h = h_cyl on the cylinder, growing linearly with the distance
    d from the cylinder to h_far at d = d_grow, h_far beyond."""
    gmsh.initialize(["-v", "0"])
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("cyl")
    occ = gmsh.model.occ
    rect = occ.addRectangle(xmin, -H, 0, xmax - xmin, 2 * H)
    disc = occ.addDisk(0, 0, 0, RCYL, RCYL)
    out, _ = occ.cut([(2, rect)], [(2, disc)])
    occ.synchronize()
    eps = 1e-6
    curves = gmsh.model.getEntities(1)

    def curves_in(x0, y0, x1, y1):
        return [c[1] for c in gmsh.model.getEntitiesInBoundingBox(
            x0 - eps, y0 - eps, -eps, x1 + eps, y1 + eps, eps, 1)]
    left = curves_in(xmin, -H, xmin, H)
    right = curves_in(xmax, -H, xmax, H)
    cyl = curves_in(-RCYL, -RCYL, RCYL, RCYL)
    assert len(left) == 1 and len(right) == 1 and len(cyl) >= 1, curves
    if periodic:
        T = [1, 0, 0, xmax - xmin, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
        gmsh.model.mesh.setPeriodic(1, right, left, T)
    f_d = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(f_d, "CurvesList", cyl)
    gmsh.model.mesh.field.setNumber(f_d, "Sampling", 400)
    f_t = gmsh.model.mesh.field.add("Threshold")
    gmsh.model.mesh.field.setNumber(f_t, "InField", f_d)
    gmsh.model.mesh.field.setNumber(f_t, "SizeMin", h_cyl)
    gmsh.model.mesh.field.setNumber(f_t, "SizeMax", h_far)
    gmsh.model.mesh.field.setNumber(f_t, "DistMin", 0.0)
    gmsh.model.mesh.field.setNumber(f_t, "DistMax", d_grow)
    gmsh.model.mesh.field.setAsBackgroundMesh(f_t)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
    gmsh.model.mesh.generate(2)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    etypes, etags, enodes = gmsh.model.mesh.getElements(2)
    gmsh.finalize()
    k = list(etypes).index(2)
    tri = np.asarray(enodes[k], dtype=np.int64).reshape(-1, 3)
    xyz = coords.reshape(-1, 3)[:, :2]
    # compact numbering over nodes used by triangles
    used = np.unique(tri)
    pos = {int(t): i for i, t in enumerate(tags)}
    idx = np.array([pos[int(t)] for t in used])
    p = xyz[idx].T.copy()
    remap = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    t = remap[tri].T.copy()
    # project cylinder vertices exactly onto the circle
    r = np.hypot(p[0], p[1])
    on = np.abs(r - RCYL) < 1e-6
    p[:, on] /= r[on]
    m1 = MeshTri1(p, t)
    m2 = MeshTri2.from_mesh(m1)
    # project mid-edge nodes of cylinder facets onto the circle
    bf = m2.boundary_facets()
    fm = m2.p[:, m2.facets[:, bf]]          # 2 x 2 x nbf
    rf = np.hypot(fm[0], fm[1])
    cf = bf[np.all(np.abs(rf - RCYL) < 1e-8, axis=0)]
    dl = m2.doflocs.copy()
    D = m2.dofs.get_facet_dofs(cf).flatten()
    dl[:, D] /= np.hypot(dl[0, D], dl[1, D])
    return _replace_doflocs(m2, dl)


def _replace_doflocs(m, dl):
    from dataclasses import replace
    return replace(m, doflocs=dl)


# ----------------------------------------------------------------------------
# forms
# ----------------------------------------------------------------------------
@BilinearForm
def a_visc(u, v, w):
    return 2.0 * ETA * ddot(sym_grad(u), sym_grad(v))


@BilinearForm
def b_div(u, q, w):
    return -q * div(u)


@LinearForm
def lin_ex(v, w):
    return v[0]


def _adv(U, G):
    # (U . grad) field with gradient G: result_i = G_ij U_j
    return np.einsum('ij...,j...->i...', G, U)


@BilinearForm
def conv_jac(u, v, w):
    U = w['uk']
    return w['rho'] * dot(_adv(U.value, grad(u)) + _adv(u, U.grad), v)


@LinearForm
def conv_res(v, w):
    U = w['uk']
    return w['rho'] * dot(_adv(U.value, U.grad), v)


@Functional
def conv_x(w):
    U = w['uk']
    return w['rho'] * _adv(U.value, U.grad)[0]


@Functional
def flux_int(w):
    return w['uk'].value[0]


@Functional
def area(w):
    return 1.0 + 0.0 * w.x[0]


@Functional
def traction_x(w):
    # force on cylinder: int (sigma n_c)_x ds with n_c = -n (n outward of fluid)
    u, p, n = w['u'], w['p'], w.n
    S = 2.0 * ETA * sym_grad(u)
    sn_x = -p.value * n[0] + S[0, 0] * n[0] + S[0, 1] * n[1]
    return -sn_x


# ----------------------------------------------------------------------------
# solver
# ----------------------------------------------------------------------------
class Problem:
    def __init__(self, setup, L, h_cyl, h_far, d_grow=2.0):
        self.setup, self.L = setup, L
        self.h_cyl, self.h_far = h_cyl, h_far
        t0 = time.time()
        periodic = setup == 'periodic'
        xmin, xmax = (-L / 2, L / 2)
        self.xmin, self.xmax = xmin, xmax
        self.mesh = m = make_mesh(xmin, xmax, h_cyl, h_far, periodic, d_grow)
        self.t_mesh = time.time() - t0
        self.ub = Basis(m, ElementVector(ElementTriP2()), intorder=INTORDER)
        self.pb = Basis(m, ElementTriP1(), intorder=INTORDER)
        Nu, Np = self.ub.N, self.pb.N
        self.Nu, self.Np = Nu, Np
        A = asm(a_visc, self.ub)
        B = asm(b_div, self.ub, self.pb)
        self.K0 = sp.bmat([[A, B.T], [B, None]], format='csr')
        self.ex = asm(lin_ex, self.ub)               # int phi_i . e_x
        self.A_fluid = asm(area, self.pb)
        # DOF classification
        ux, uy = self.ub.split_indices()
        self.ux, self.uy = ux, uy
        dlu = self.ub.doflocs
        dlp = self.pb.doflocs
        self.dlu, self.dlp = dlu, dlp
        tol = 1e-8
        x, y = dlu[0], dlu[1]
        r = np.hypot(x, y)
        self.cyl_u = np.nonzero(np.abs(r - RCYL) < tol)[0]
        self.wall_u = np.nonzero(np.abs(np.abs(y) - H) < tol)[0]
        self.left_u = np.nonzero(np.abs(x - xmin) < tol)[0]
        self.right_u = np.nonzero(np.abs(x - xmax) < tol)[0]
        # periodic identification: full -> reduced
        N = Nu + Np
        full2red = np.full(N, -1, dtype=np.int64)
        if periodic:
            slave = np.zeros(N, dtype=bool)
            master_of = np.arange(N)
            # velocity: match (component, y)
            comp = np.zeros(Nu, dtype=np.int64)
            comp[uy] = 1
            for c in (0, 1):
                lft = self.left_u[comp[self.left_u] == c]
                rgt = self.right_u[comp[self.right_u] == c]
                ol, orr = np.argsort(dlu[1, lft]), np.argsort(dlu[1, rgt])
                assert len(lft) == len(rgt)
                assert np.max(np.abs(dlu[1, lft[ol]] - dlu[1, rgt[orr]])) < 1e-9
                slave[rgt[orr]] = True
                master_of[rgt[orr]] = lft[ol]
            lp = np.nonzero(np.abs(dlp[0] - xmin) < tol)[0]
            rp = np.nonzero(np.abs(dlp[0] - xmax) < tol)[0]
            ol, orr = np.argsort(dlp[1, lp]), np.argsort(dlp[1, rp])
            assert len(lp) == len(rp)
            assert np.max(np.abs(dlp[1, lp[ol]] - dlp[1, rp[orr]])) < 1e-9
            slave[Nu + rp[orr]] = True
            master_of[Nu + rp[orr]] = Nu + lp[ol]
            nm = np.nonzero(~slave)[0]
            full2red[nm] = np.arange(len(nm))
            full2red[slave] = full2red[master_of[slave]]
        else:
            full2red = np.arange(N)
        self.full2red = full2red
        Nr = int(full2red.max()) + 1
        self.P = sp.csr_matrix((np.ones(N), (np.arange(N), full2red)),
                               shape=(N, Nr))
        self.Nr = Nr
        # Dirichlet data (reduced numbering) and boundary values (full)
        xD = np.zeros(N)
        if periodic:
            Du = np.concatenate([self.cyl_u, self.wall_u])
            Dp = np.array([Nu + int(np.argmin(np.hypot(dlp[0] - xmin,
                                                       dlp[1])))])
            # pressure datum: one pressure DOF (on x = xmin, y ~ 0)
            D = np.concatenate([Du, Dp])
        else:
            inlet_x = self.left_u[np.isin(self.left_u, ux)]
            inlet_y = self.left_u[np.isin(self.left_u, uy)]
            out_y = self.right_u[np.isin(self.right_u, uy)]
            D = np.unique(np.concatenate([self.cyl_u, self.wall_u,
                                          inlet_x, inlet_y, out_y]))
            yy = dlu[1, inlet_x]
            xD[inlet_x] = 1.5 * UMEAN * (1.0 - (yy / H) ** 2)
        self.D_full = D
        self.xD = xD
        self.D_red = np.unique(full2red[D])
        # flux constraint (periodic): c . u = 2 H U with c = ex / L
        self.c_full = np.zeros(N)
        self.c_full[:Nu] = self.ex / L
        self.t_setup = time.time() - t0

    # -- residual of the momentum + continuity equations (full numbering) --
    def residual_full(self, x, G, rho):
        r = self.K0 @ x
        if rho != 0.0:
            uk = self.ub.interpolate(x[:self.Nu])
            r[:self.Nu] += asm(conv_res, self.ub, uk=uk, rho=rho)
        r[:self.Nu] -= G * self.ex
        return r

    def jacobian_full(self, x, rho):
        if rho == 0.0:
            return self.K0
        uk = self.ub.interpolate(x[:self.Nu])
        J = asm(conv_jac, self.ub, uk=uk, rho=rho)
        return self.K0 + sp.bmat([[J, None], [None, sp.csr_matrix(
            (self.Np, self.Np))]], format='csr')

    def solve(self, re, tol=1e-10, maxit=40, x0=None, G0=0.0):
        """Steady NS by Newton's method (one linear solve for Stokes).

        The flux constraint is eliminated by a Schur complement: with the LU
        factors of the velocity-pressure Jacobian J, solve J a = -R and
        J b = -g_col, then dG from the (linear) flux equation.  The LU of J is
        reused for further (chord) steps as long as the residual drops by a
        factor >= 10 per step; otherwise J is re-assembled and re-factorised."""
        rho = re * ETA / (UMEAN * RCYL)
        periodic = self.setup == 'periodic'
        P, PT = self.P, self.P.T.tocsr()
        Nr = self.Nr
        if x0 is None:
            xr = np.zeros(Nr)
            xr[self.full2red[self.D_full]] = self.xD[self.D_full]
            G = 0.0
        else:   # previous solution (same boundary data)
            xr = np.zeros(Nr)
            xr[self.full2red] = x0
            G = G0
        Dr = self.D_red
        free = np.setdiff1d(np.arange(Nr), Dr)
        cr = (PT @ self.c_full)[free]       # flux row (free reduced DOFs)
        gcol = -(PT @ np.concatenate([self.ex, np.zeros(self.Np)]))[free]
        target = 2.0 * H * UMEAN
        hist, nfac = [], 0
        t0 = time.time()
        lu, b = getattr(self, '_lu', (None, None))   # reuse last LU
        prev = None
        for it in range(maxit):
            x = P @ xr
            R = (PT @ self.residual_full(x, G, rho))[free]
            fres = (cr @ xr[free] - target) if periodic else 0.0
            nres = np.hypot(np.linalg.norm(R), abs(fres) * self.L)
            hist.append(nres)
            if nres < tol * max(1.0, hist[0]) or (rho == 0.0 and it >= 1):
                break
            if lu is None or (prev is not None and nres > 0.1 * prev):
                J = (PT @ self.jacobian_full(x, rho) @ P).tocsr()
                lu = spla.splu(J[free][:, free].tocsc(), permc_spec='COLAMD')
                nfac += 1
                b = lu.solve(-gcol) if periodic else None
                self._lu = (lu, b)
            prev = nres
            a = lu.solve(-R)
            if periodic:
                # flux equation: cr.(x + a + dG b) = target
                dG = -(fres + cr @ a) / (cr @ b)
                d = a + dG * b
                G += dG
            else:
                d = a
            xr[free] += d
        self.t_solve = time.time() - t0
        self.newton_hist = hist
        self.n_factor = nfac
        x = P @ xr
        return x, G, rho

    def drag(self, x, G, rho):
        R = self.residual_full(x, G, rho)
        Rr = self.P.T @ R
        ux_red_cyl = np.unique(self.full2red[np.intersect1d(self.cyl_u,
                                                            self.ux)])
        ux_red_wall = np.unique(self.full2red[np.intersect1d(self.wall_u,
                                                             self.ux)])
        F_vol = -np.sum(Rr[ux_red_cyl])
        F_wall = -np.sum(Rr[ux_red_wall])
        # surface traction
        m = self.mesh
        bf = m.boundary_facets()
        mid = m.p[:, m.facets[:, bf]].mean(axis=1)
        cf = bf[np.hypot(mid[0], mid[1]) < RCYL + 1e-3]
        fbu = FacetBasis(m, ElementVector(ElementTriP2()), facets=cf,
                         intorder=INTORDER + 2)
        fbp = FacetBasis(m, ElementTriP1(), facets=cf, intorder=INTORDER + 2)
        u = fbu.interpolate(x[:self.Nu])
        p = fbp.interpolate(x[self.Nu:])
        F_surf = traction_x.assemble(fbu, u=u, p=p)
        uk = self.ub.interpolate(x[:self.Nu])
        conv = conv_x.assemble(self.ub, uk=uk, rho=rho) if rho else 0.0
        flux = flux_int.assemble(self.ub, uk=uk) / self.L
        A_cyl = (self.xmax - self.xmin) * 2 * H - self.A_fluid
        return dict(F_vol=F_vol, A_cyl=A_cyl, F_surf=F_surf, F_wall=F_wall,
                    GA=G * self.A_fluid, conv=conv, flux=flux, G=G)


# ----------------------------------------------------------------------------
def richardson(hs, Ks):
    """Observed order from the last three levels (h halving) and Richardson
    extrapolation from the last two; error estimate = |K_extrap - K_finest|
    (plus the change of the extrapolation w.r.t. the previous pair)."""
    Ks = np.asarray(Ks, float)
    out = dict(p=np.nan, K=Ks[-1], err=np.nan)
    if len(Ks) < 3:
        if len(Ks) == 2:
            out['err'] = abs(Ks[-1] - Ks[-2])
        return out
    d1, d2 = Ks[-2] - Ks[-3], Ks[-1] - Ks[-2]
    ratio = hs[-2] / hs[-1]
    if d2 == 0.0:
        return dict(p=np.inf, K=Ks[-1], err=0.0)
    q = d1 / d2
    p = np.log(abs(q)) / np.log(ratio) if q > 0 else np.nan
    pe = p if (np.isfinite(p) and 1.0 <= p <= 8.0) else 2.0
    Kx = Ks[-1] + d2 / (ratio ** pe - 1.0)
    err = abs(Kx - Ks[-1])
    if len(Ks) >= 3:
        Kx_prev = Ks[-2] + d1 / (ratio ** pe - 1.0)
        err = max(err, abs(Kx - Kx_prev))
    return dict(p=p, K=Kx, err=err)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--levels', type=int, default=4)
    ap.add_argument('--h-cyl0', type=float, default=0.16)
    ap.add_argument('--h-far0', type=float, default=1.0)
    ap.add_argument('--x-half', type=float, default=20.0)
    ap.add_argument('--cases', default='all')
    ap.add_argument('--out', default=HERE)
    ap.add_argument('--quick', action='store_true')
    args = ap.parse_args()
    T0 = time.time()
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, scipy "
          f"{scipy.__version__}, scikit-fem {skfem.__version__}, gmsh "
          f"{gmsh.__version__}", flush=True)
    # (setup, L, list of Re)
    cases = [('isolated', 2 * args.x_half, [0.0, 0.1]),
             ('periodic', 10.0, [0.0, 0.1, 1.0]),
             ('periodic', 15.0, [0.0, 0.1, 1.0]),
             ('periodic', 30.0, [0.0, 0.1, 1.0])]
    if args.cases != 'all':
        keep = args.cases.split(',')
        cases = [c for c in cases if f"{c[0][0]}{int(c[1])}" in keep]
    rows = []
    results = {}
    centre = centre0 = None
    for setup, L, res in cases:
        for lev in range(args.levels):
            hc = args.h_cyl0 / 2 ** lev
            hf = args.h_far0 / 2 ** lev
            pr = Problem(setup, L, hc, hf)
            ndof = pr.Nr + (1 if setup == 'periodic' else 0)
            print(f"[{time.time()-T0:7.1f}s] {setup} L={L:g} level {lev}: "
                  f"h_cyl={hc:g} h_far={hf:g} elements={pr.mesh.t.shape[1]} "
                  f"dofs={ndof} (mesh {pr.t_mesh:.1f}s, setup "
                  f"{pr.t_setup:.1f}s)", flush=True)
            x, G = None, 0.0
            for re in res:
                x, G, rho = pr.solve(re, x0=x, G0=G)
                d = pr.drag(x, G, rho)
                Kv, Ks = d['F_vol'] / (ETA * UMEAN), d['F_surf'] / (ETA * UMEAN)
                line = (f"    Re={re:g}: K_vol={Kv:.8f} K_surf={Ks:.8f} "
                        f"iters={len(pr.newton_hist)-1} LU={pr.n_factor} "
                        f"res={pr.newton_hist[-1]:.1e}"
                        f" solve {pr.t_solve:.1f}s")
                Kc = Kv + d['G'] * d['A_cyl'] / (ETA * UMEAN)
                if setup == 'periodic':
                    line += f" K_vol+G*A_cyl={Kc:.8f}"
                    bal = d['GA'] - d['F_vol'] - d['F_wall']
                    line += (f"\n      G={d['G']:.8f} G*A={d['GA']:.8f} "
                             f"F_wall={d['F_wall']:.8f} G*A-F_cyl-F_wall="
                             f"{bal:.2e} conv={d['conv']:.2e} flux/(2H)="
                             f"{d['flux']/(2*H):.12f}")
                print(line, flush=True)
                rows.append(dict(setup=setup, re=re, cell_length_R=L,
                                 h_cylinder_R=hc, h_far_R=hf, n_dofs=ndof,
                                 K_volume=Kv, K_surface=Ks,
                                 K_volume_plus_GAcyl=Kc,
                                 G=d['G'], GA_fluid=d['GA'],
                                 F_wall=d['F_wall'], conv=d['conv'],
                                 flux_over_2H=d['flux'] / (2 * H)))
                results.setdefault((setup, L, re), []).append((hc, Kv, Ks, Kc))
                if (setup == 'periodic' and L == 15.0 and re == 0.1
                        and lev == args.levels - 1):
                    centre = centreline(pr, x, L)
                if (setup == 'periodic' and L == 15.0 and re == 0.0
                        and lev == args.levels - 1):
                    centre0 = centreline(pr, x, L)
                    sym = symmetry(pr, x, L)
                    print(f"      fore-aft symmetry (Stokes, L=15): "
                          f"max|u(x,y)-u(-x,y)|={sym[0]:.2e}, "
                          f"max|v(x,y)+v(-x,y)|={sym[1]:.2e}", flush=True)
                    results['sym'] = sym
    # tables
    ext = []
    print("\nConvergence (K_volume; K_surface):")
    for key, lst in results.items():
        if key == 'sym':
            continue
        setup, L, re = key
        hs = [a[0] for a in lst]
        Kv = [a[1] for a in lst]
        Ks = [a[2] for a in lst]
        Kc = [a[3] for a in lst]
        rv, rs, rc = (richardson(hs, Kv), richardson(hs, Ks),
                      richardson(hs, Kc))
        print(f"  {setup} L={L:g} Re={re:g}")
        for i, (h, kv, ks, kc) in enumerate(lst):
            dv = '' if i == 0 else f"{kv - Kv[i-1]:+.3e}"
            ds = '' if i == 0 else f"{ks - Ks[i-1]:+.3e}"
            print(f"    h_cyl={h:<8g} K_vol={kv:.8f} {dv:>11}  "
                  f"K_surf={ks:.8f} {ds:>11}"
                  + (f"  K_vol+G*A_cyl={kc:.8f}" if setup == 'periodic'
                     else ''))
        print(f"    order p_vol={rv['p']:.2f} extrap K={rv['K']:.8f} "
              f"+- {rv['err']:.1e};  p_surf={rs['p']:.2f} extrap "
              f"K={rs['K']:.8f} +- {rs['err']:.1e}"
              + (f";  K_vol+G*A_cyl extrap {rc['K']:.8f} +- {rc['err']:.1e}"
                 if setup == 'periodic' else ''))
        ext.append(dict(setup=setup, re=re, cell_length_R=L,
                        K_volume_extrap=rv['K'], K_volume_err=rv['err'],
                        order_volume=rv['p'], K_surface_extrap=rs['K'],
                        K_surface_err=rs['err'], order_surface=rs['p'],
                        K_volume_plus_GAcyl_extrap=(rc['K'] if setup ==
                                                    'periodic' else rv['K']),
                        K_volume_plus_GAcyl_err=(rc['err'] if setup ==
                                                 'periodic' else rv['err']),
                        K_volume_finest=Kv[-1],
                        h_cylinder_finest=hs[-1], n_levels=len(Kv)))
    if not args.quick:
        write_csv(os.path.join(args.out, 'newtonian_drag.csv'), rows,
                  ['setup', 're', 'cell_length_R', 'h_cylinder_R', 'h_far_R',
                   'n_dofs', 'K_volume', 'K_surface', 'K_volume_plus_GAcyl', 'G', 'GA_fluid',
                   'F_wall', 'conv', 'flux_over_2H'])
        write_csv(os.path.join(args.out, 'newtonian_drag_extrapolated.csv'),
                  ext, ['setup', 're', 'cell_length_R', 'K_volume_extrap',
                        'K_volume_err', 'order_volume', 'K_surface_extrap',
                        'K_surface_err', 'order_surface',
                        'K_volume_plus_GAcyl_extrap', 'K_volume_plus_GAcyl_err',
                        'K_volume_finest', 'h_cylinder_finest', 'n_levels'])
        if centre is not None:
            if centre0 is not None:
                for a, b in zip(centre, centre0):
                    a['u_over_U_stokes'] = b['u_over_U']
            else:
                for a in centre:
                    a['u_over_U_stokes'] = np.nan
            write_csv(os.path.join(args.out, 'centreline_u_L15_re0.1.csv'),
                      centre, ['x_R', 'u_over_U', 'u_over_U_stokes',
                               'inside_cylinder'])
    # comparison
    iso = [e for e in ext if e['setup'] == 'isolated']
    for e in ext:
        ref = [i for i in iso if i['re'] == e['re']]
        rel = ''
        if ref and e['setup'] == 'periodic':
            k0 = ref[0]['K_volume_extrap']
            rel = (f" ({100*(e['K_volume_extrap']/k0-1):+.4f} % vs isolated);"
                   f" K+G*A_cyl={e['K_volume_plus_GAcyl_extrap']:.6f} +- "
                   f"{e['K_volume_plus_GAcyl_err']:.1e} "
                   f"({100*(e['K_volume_plus_GAcyl_extrap']/k0-1):+.5f} %)")
        print(f"  {e['setup']:8s} L={e['cell_length_R']:<4g} Re={e['re']:<4g}"
              f" K={e['K_volume_extrap']:.6f} +- {e['K_volume_err']:.1e}"
              f"{rel}")
    print(f"total wall time {time.time()-T0:.1f}s", flush=True)


def centreline(pr, x, L):
    xs = np.arange(-L / 2, L / 2 + 1e-9, 0.25)
    out = []
    inside = np.abs(xs) < RCYL - 1e-12
    pts = np.vstack([xs[~inside], np.zeros((~inside).sum())])
    # nudge the points on the cell ends / cylinder surface slightly inside
    pts[0] = np.clip(pts[0], -L / 2 + 1e-10, L / 2 - 1e-10)
    pts[0] = np.where(np.abs(pts[0]) <= RCYL + 1e-12,
                      np.sign(pts[0]) * (RCYL + 1e-10), pts[0])
    ux = _probe_component(pr, pts, x, 0)
    j = 0
    for xi, ins in zip(xs, inside):
        if ins:
            out.append(dict(x_R=xi, u_over_U=0.0, inside_cylinder=1))
        else:
            out.append(dict(x_R=xi, u_over_U=ux[j] / UMEAN, inside_cylinder=0))
            j += 1
    return out


def _probe_component(pr, pts, x, comp):
    """Value of velocity component comp at points pts (2 x n).  The element
    containing each point is found on the straight-sided mesh (MeshTri2 has
    no element finder); the reference coordinates are then obtained by
    inverting the isoparametric map of that element."""
    b = pr.ub
    m1 = MeshTri1(pr.mesh.p, pr.mesh.t)
    cells = m1.element_finder()(*pts)
    ref = b.mapping.invF(pts[:, :, np.newaxis], tind=cells)
    val = np.zeros(pts.shape[1])
    xu = x[:pr.Nu]
    for k in range(b.Nbfun):
        phi = b.elem.gbasis(b.mapping, ref, k, tind=cells)[0]
        val += phi.value[comp].ravel() * xu[b.element_dofs[k, cells]]
    return val


def symmetry(pr, x, L):
    rng = np.random.default_rng(1)
    pts = []
    while len(pts) < 2000:
        q = np.array([rng.uniform(-L / 2 + 1e-6, L / 2 - 1e-6),
                      rng.uniform(-H + 1e-6, H - 1e-6)])
        if np.hypot(*q) > RCYL + 1e-6:
            pts.append(q)
    pts = np.array(pts).T
    mir = pts * np.array([[-1.0], [1.0]])
    u1, u2 = _probe_component(pr, pts, x, 0), _probe_component(pr, mir, x, 0)
    v1, v2 = _probe_component(pr, pts, x, 1), _probe_component(pr, mir, x, 1)
    return float(np.max(np.abs(u1 - u2))), float(np.max(np.abs(v1 + v2)))


def write_csv(path, rows, cols):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r[c]) for c in cols])
    print(f"wrote {path}")


def _fmt(v):
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return str(v)
    return repr(float(v))


if __name__ == '__main__':
    main()
