//! Which law [`GuaranteedCoverage`](super::GuaranteedCoverage) and [`Agent`](super::Agent)
//! steer by.

/// The outer layer's law: what each robot descends and how far it may step.
///
/// Both laws report the paper's certificate every step (gVᵢ as `cell`, dgVᵢ as `outer_cell`,
/// the Proposition 1 bound) and both run the same momentum descent and unicycle tracking;
/// they differ in the target and in the step's limit.
///
/// # `Paper` (the default)
///
/// The paper's law (§IV): the target is the centroid of the guaranteed cell gVᵢ, the step is
/// limited by the speed only; see [`GuaranteedCoverage`](super::GuaranteedCoverage).
///
/// # `SafePower`
///
/// **Target.** The expected cost of a partition $W$ for beliefs
/// $p_i \sim \mathcal N(\mu_i, \Sigma_i)$ (position block) is
/// $J = \sum_i \int_{W_i} (\Vert q - \mu_i\Vert^2 + \operatorname{tr}\Sigma_i)\thinspace \varphi(q)\thinspace dq$,
/// since $\mathbb E\Vert q - p_i\Vert^2 = \Vert q - \mu_i\Vert^2 + \operatorname{tr}\Sigma_i$. For
/// fixed beliefs it is least when every $q$ goes to a robot of least
/// $f_i(q) = \Vert q - \mu_i\Vert^2 + \operatorname{tr}\Sigma_i$: the power diagram of the means
/// with weights $w_i = -\operatorname{tr}\Sigma_i$
/// ([`power_cells`](crate::geometry::power_cells)). A surer robot takes more.
///
/// On that partition $J(\mu) = \int_{\mathcal S} \min_i f_i(q)\thinspace \varphi(q)\thinspace dq$.
/// Differentiating $\sum_i \int_{P_i(\mu)} f_i \varphi$ in $\mu_i$ (Reynolds' transport theorem)
/// gives the interior term $\int_{P_i} 2(\mu_i - q)\varphi = 2 m_i(\mu_i - c_i)$ ($m_i$, $c_i$
/// the mass and centroid of the power cell $P_i$) plus, for every moving edge shared by $P_k$
/// and $P_l$, $\int (f_k - f_l)\thinspace \varphi\thinspace (v \cdot n)\thinspace ds$. On that edge
/// $f_k = f_l$ (it is where the two powers are equal: the integrand $\min_i f_i$ is
/// continuous across it), so every boundary term vanishes; the region's own edges do not
/// move. Hence $\nabla_{\mu_i} J = 2 m_i (\mu_i - c_i)$, and with the Hessian scaling
/// $1/(2m_i)$ the law descends $\mu_i - c_i$, as the paper's does with the gV centroid. With
/// equal covariances the weights are equal, the power cells are the Voronoi cells of the
/// means, and this is Lloyd's method on the estimates.
///
/// **Safety.** gVᵢ is convex: it is the region intersected with
/// $\lbrace q : \Vert q - c_j\Vert - \Vert q - c_i\Vert \ge r_i + r_j\rbrace$ for every $j$, and in
/// coordinates $(x, y)$ along and across the axis from the midpoint toward $c_i$ that set is
/// $x \ge a\sqrt{1 + y^2/b^2}$ ($a = (r_i + r_j)/2$, $b^2 = d_{ij}^2/4 - a^2$): the epigraph of a
/// convex function. So the disk of radius $\delta_i$ about $\mu_i$ lies in gVᵢ exactly when
/// $\delta_i$ is at most $\mu_i$'s depth in the polygon, its least distance to an edge line
/// ([`convex_depth`](crate::geometry::convex_depth)), and $gV_i \ominus \rho$ is the polygon
/// clipped by its edge lines moved in by $\rho$ ([`shrink_convex`](crate::geometry::shrink_convex)).
///
/// The step $w_i$ is limited to $\Vert w_i\Vert \le \operatorname{depth}_{gV_i}(\mu_i) - r_i - b_i$,
/// $b_i$ the robot's body radius, so the next mean $\mu_i + w_i$ lies in
/// $gV_i \ominus (r_i + b_i)$. The claim, precisely: suppose that at the start $t_k$ of a period
/// (a) every robot's true position $p_j(t_k)$ lies in the disk it planned with (the paper's
/// probabilistic guarantee, probability `confidence` per robot), and (b) over the period
/// robot $i$'s true path is no longer than its commanded step $\Vert w_i\Vert$ (the tracker never
/// commands a forward speed above $\Vert w_i\Vert/\Delta t$; slip breaks it, so fold a slip bound
/// into $b_i$). Then for every $t$ in the period
/// $\Vert p_i(t) - \mu_i\Vert \le \Vert p_i(t) - p_i(t_k)\Vert + \Vert p_i(t_k) - \mu_i\Vert \le \Vert w_i\Vert + r_i$,
/// so the body $B(p_i(t), b_i) \subseteq B(\mu_i, \Vert w_i\Vert + r_i + b_i) \subseteq gV_i \subseteq V_i(p(t_k))$,
/// the true Voronoi cell of the positions at $t_k$. Those cells have disjoint interiors, so
/// no two bodies overlap ($\Vert p_i - p_j\Vert \ge b_i + b_j$ all through the period) and every
/// body stays in the region. Only (a) at the common instant $t_k$ is needed, not that the
/// robots plan from the same disks: an [`Agent`](super::Agent) whose neighbour's disk was
/// grown for its age still has a gVᵢ inside $V_i(p(t_k))$. Periods that are not
/// synchronised across robots are not covered.
///
/// **When gV is too thin.** If $\mu_i$ is less than $r_i + b_i$ deep in gVᵢ, the step is kept
/// in the Voronoi cell $V_i(\mu)$ of the *means* instead, shrunk likewise:
/// $\Vert w_i\Vert \le \operatorname{depth}_{V_i(\mu)}(\mu_i) - r_i - b_i$. That certifies less —
/// not that the robot stays in its true Voronoi cell — but still that no two bodies meet: by
/// the same triangle inequality robot $i$'s body stays on its side of every bisector of the
/// means, which every robot computes alike from the shared disk centres, and
/// $gV_i \subseteq V_i(\mu)$ (a mean lies in its own disk), so robots taking either kind of
/// step are kept apart by the same lines. If $\mu_i$ is not even $r_i + b_i$ deep in
/// $V_i(\mu)$ (a neighbour's mean is closer than about twice that), the robot backs off
/// toward the vertex average of $V_i(\mu) \ominus (r_i + b_i)$, at most that far, without a
/// certificate; if that set is empty it stays. (A first version stayed whenever gV was too
/// thin: crowded neighbours then waited for each other for good, and motion noise, which moves
/// a robot commanded to stand still, drifted the waiting robots into contact.)
///
/// **Reports.** `cell` and `outer_cell` are gVᵢ and dgVᵢ and `centroid_error_bound` is
/// Proposition 1's, as under `Paper`; `centroid` is the centroid of the power cell (`None`
/// when it has no mass), `expected_cost` its share of $J$, and `target` the point steered
/// to: the power centroid normally, the vertex average of $V_i(\mu) \ominus (r_i + b_i)$ when
/// backing off, the mean itself when staying.
///
/// ```
/// use coverage_control::coverage::Gaussian;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::{ConvexPolygon, convex_depth};
/// use coverage_control::planner::{
///     CoverageLaw, GuaranteedCoverage, GuaranteedCoverageOptions, Planner, RobotInput, StepInput,
/// };
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let density = Gaussian::isotropic(Point2::new(2.0, 2.0), 3.0)?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-3, 4.0, std::f64::consts::TAU)?;
/// let options = GuaranteedCoverageOptions {
///     law: CoverageLaw::SafePower,
///     body_radius: 0.2,
///     ..GuaranteedCoverageOptions::default()
/// };
/// let mut planner = GuaranteedCoverage::new(region, density, motion, sensor, options)?;
/// // Robot 0 is much less sure of where it is than robot 1.
/// planner.add_robot(0, Vector3::new(4.0, 3.0, 0.0), Matrix3::identity() * 1e-2)?;
/// planner.add_robot(1, Vector3::new(6.0, 3.0, 0.0), Matrix3::identity() * 1e-4)?;
/// planner.set_body_radius(1, 0.3)?;
/// let idle = |id| RobotInput::new(id, Vector2::zeros());
/// let out = planner.step(&StepInput { dt: 0.1, robots: vec![idle(0), idle(1)] })?;
/// for ((report, command), body) in out.reports.iter().zip(&out.commands).zip([0.2, 0.3]) {
///     // Each moves, and its next mean keeps its disk and body inside gV.
///     assert!(command.velocity.norm() > 0.0);
///     let next = report.disk.center() + command.velocity * 0.1;
///     assert!(convex_depth(&report.cell, &next).unwrap() >= report.disk.radius() + body - 1e-12);
/// }
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(
    any(feature = "serde", feature = "scenario"),
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum CoverageLaw {
    /// The paper's law: momentum descent on the gV centroid.
    #[default]
    Paper,
    /// Descent of the expected cost over the power cells, each step kept inside
    /// $gV_i \ominus (r_i + b_i)$, or where that is too thin inside $V_i(\mu) \ominus (r_i + b_i)$.
    SafePower,
}
