//! Benchmark of the solid solver on a ~3000-element layered block shaped like a vocal
//! fold cross-section (9 mm x 11 mm, four layers: muscle, ligament, SLP, epithelium,
//! E from Hájek et al. Table 2, nu = 0.49, rho = 1040 kg/m^3, Rayleigh damping),
//! clamped laterally, with a 200 Pa follower pressure on the medial surface.
//!
//! Prints one JSON object: timings [s] of the assembly of f_int + K_T, one numeric
//! LU factorization, HHT-alpha steps (dt = 1e-4 s, alpha = -0.1, Newton iterations
//! counted) and a 10-mode modal analysis. Run with
//! `cargo run --release -p voxrs-fem --example bench_solid`.

#![allow(clippy::needless_range_loop)]

use std::time::Instant;
use voxrs_fem::linsolve::SparseLu;
use voxrs_fem::mesh::{CellKind, Mesh};
use voxrs_fem::solid::{
    modal, HhtIntegrator, HhtOptions, MaterialModel, SolidMaterial, SolidModel, SolidState,
};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn layered_mesh() -> Mesh {
    // Columns per layer from lateral (x = 0) to medial (x = 9 mm).
    let layers = [(6.45e-3, 55usize), (1.5e-3, 20), (1.0e-3, 20), (0.05e-3, 5)];
    let mut xs = vec![0.0];
    let mut col_region = vec![];
    for (r, &(w, n)) in layers.iter().enumerate() {
        let x0 = *xs.last().unwrap();
        for i in 1..=n {
            xs.push(x0 + w * i as f64 / n as f64);
            col_region.push(r as u32);
        }
    }
    let ny = 30;
    let height = 11e-3;
    let nx = xs.len() - 1;
    let mut nodes = vec![];
    for j in 0..=ny {
        for &x in &xs {
            nodes.push([x, height * j as f64 / ny as f64]);
        }
    }
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut cells = vec![];
    let mut regions = vec![];
    for j in 0..ny {
        for i in 0..nx {
            cells.push((
                CellKind::Quad4,
                vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
            ));
            regions.push(col_region[i]);
        }
    }
    let mut mesh = Mesh::new(nodes, &cells, regions).unwrap();
    for (r, name) in ["muscle", "ligament", "slp", "epithelium"]
        .iter()
        .enumerate()
    {
        mesh.set_region_name(r as u32, name);
    }
    mesh.tag_boundary_where("lateral", |p| p[0].abs() < 1e-12)
        .unwrap();
    mesh.tag_boundary_where("medial", |p| (p[0] - 9e-3).abs() < 1e-12)
        .unwrap();
    mesh
}

fn main() {
    let mesh = layered_mesh();
    let n_cells = mesh.n_cells();
    let mat = |e: f64, a: f64, b: f64| {
        SolidMaterial::new(MaterialModel::StVenantKirchhoff, e, 0.49, 1040.0, a, b).unwrap()
    };
    let materials = [
        (0, mat(65e3, 116.5279, 4e-4)),
        (1, mat(8e3, 116.5279, 4e-4)),
        (2, mat(2e3, 60.3776, 6e-4)),
        (3, mat(25e3, 116.5279, 4e-4)),
    ];
    let t = Instant::now();
    let mut model = SolidModel::new(mesh, &materials).unwrap();
    model.fix("lateral", &[0, 1]).unwrap();
    model.add_pressure("medial", 200.0).unwrap();
    let build_s = t.elapsed().as_secs_f64();
    let n = model.n_dofs();

    // Assembly of f_int and K_T at a deformed state (a few percent of smooth strain).
    let mut u = vec![0.0; n];
    for (i, p) in model.mesh().nodes().iter().enumerate() {
        u[2 * i] = 0.02 * p[0] + 0.01 * p[1];
        u[2 * i + 1] = -0.01 * p[0] + 0.03 * p[0] * p[1] / 11e-3;
    }
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; model.pattern().nnz()];
    let mut ta = vec![];
    for _ in 0..15 {
        let t = Instant::now();
        model
            .internal_force(&u, Some(&mut f), Some(&mut k))
            .unwrap();
        ta.push(t.elapsed().as_secs_f64());
    }
    // Numeric LU of the tangent (symbolic analysis once).
    let mut kk = k.clone();
    for (a, m) in kk.iter_mut().zip(&model.mass_matrix().values) {
        *a += 1e8 * m;
    }
    model.apply_constraints(Some(&mut kk), None);
    let t = Instant::now();
    let mut lu = SparseLu::new(model.pattern().clone()).unwrap();
    let symbolic_s = t.elapsed().as_secs_f64();
    let mut tf = vec![];
    for _ in 0..7 {
        let t = Instant::now();
        lu.factorize(&kk).unwrap();
        tf.push(t.elapsed().as_secs_f64());
    }
    // HHT steps from rest under the pressure.
    let mut hht = HhtIntegrator::new(
        model.clone(),
        SolidState::zeros(n),
        HhtOptions::new(-0.1, 1e-4),
    )
    .unwrap();
    let mut ts = vec![];
    let mut iters = vec![];
    for _ in 0..20 {
        let t = Instant::now();
        let r = hht.step().unwrap();
        ts.push(t.elapsed().as_secs_f64());
        iters.push(r.newton_iterations);
    }
    // Modal analysis, 10 modes.
    let t = Instant::now();
    let modes = modal::natural_frequencies(&model, 10).unwrap();
    let modal_s = t.elapsed().as_secs_f64();
    let freqs: Vec<String> = modes.freq_hz.iter().map(|f| format!("{f:.3}")).collect();
    let it: Vec<String> = iters.iter().map(|i| i.to_string()).collect();
    println!(
        "{{\"n_cells\": {n_cells}, \"n_dofs\": {n}, \"nnz\": {}, \"threads\": {}, \
         \"model_build_s\": {build_s:.6}, \"assembly_fint_tangent_s\": {:.6}, \
         \"lu_symbolic_s\": {symbolic_s:.6}, \"lu_numeric_factorization_s\": {:.6}, \
         \"hht_step_s_median\": {:.6}, \"hht_first_step_s\": {:.6}, \
         \"hht_newton_iterations\": [{}], \"modal_10_modes_s\": {modal_s:.6}, \
         \"modal_freq_hz\": [{}]}}",
        model.pattern().nnz(),
        voxrs_fem::assembly::current_num_threads(),
        median(ta),
        median(tf),
        median(ts[1..].to_vec()),
        ts[0],
        it.join(", "),
        freqs.join(", ")
    );
}
