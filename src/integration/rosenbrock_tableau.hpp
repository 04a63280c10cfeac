#pragma once
/// @file rosenbrock_tableau.hpp
/// Coefficients of stiffly accurate, L-stable Rosenbrock (ROW) methods in the form of Hairer &
/// Wanner (Solving Ordinary Differential Equations II, 2nd ed., sec. IV.7, eqs. (7.4) and the
/// transformed form used by their code rodas.f), which needs no matrix-vector product with J:
///
///   (1/(h gamma) I - J) u_i = f(t0 + alpha_i h, y0 + sum_{j<i} a_ij u_j)
///                             + sum_{j<i} (c_ij / h) u_j + gamma_i h (df/dt)(t0, y0),
///   y1 = y0 + sum_i m_i u_i,        y1 - y1_hat = sum_i e_i u_i   (embedded error estimate),
///
/// with J = df/dy(t0, y0). In terms of the classical coefficients (alpha_ij, gamma_ij, b_i) of
/// eq. (7.4), Gamma = (gamma_ij) lower triangular with diagonal gamma:
///   a = (alpha_ij) Gamma^-1,  C = diag(1/gamma) - Gamma^-1,  m^T = b^T Gamma^-1,
///   alpha_i = sum_j alpha_ij,  gamma_i = sum_j gamma_ij,  u_i = Gamma k_i.
/// Dense output (both tableaus here), theta = (t - t0) / h in [0, 1]:
///   y(t0 + theta h) = (1 - theta) y0 + theta (y1 + (1 - theta) (H_1 + theta (H_2 + theta H_3))),
///   H_r = sum_i h_ri u_i   (H_3 = 0 where the tableau has two rows).

namespace tcpfinger::rosenbrock {

inline constexpr int kMaxStages = 8;
inline constexpr int kMaxDenseRows = 3;

/// A Rosenbrock method in the transformed form above. Entries beyond `stages` are zero; a and c
/// are strictly lower triangular (row i = stage i, 0-based).
struct Tableau {
  const char* name;
  int stages;          ///< s
  int order;           ///< classical order p of y1
  int embedded_order;  ///< order of y1_hat (the error estimate is O(h^(embedded_order + 1)))
  int dense_order;     ///< order of the dense output
  double gamma;        ///< diagonal gamma_ii
  double a[kMaxStages][kMaxStages];
  double c[kMaxStages][kMaxStages];
  double alpha[kMaxStages];             ///< stage times alpha_i
  double gamma_sum[kMaxStages];         ///< gamma_i = sum_j gamma_ij (coefficient of h df/dt)
  double m[kMaxStages];                 ///< solution weights
  double e[kMaxStages];                 ///< error weights
  int dense_rows;                       ///< 2 or 3
  double h[kMaxDenseRows][kMaxStages];  ///< dense-output coefficients h_ri
};

/// RODAS4: Hairer & Wanner, Solving ODEs II (2nd ed., 1996), sec. VI.4 (the method RODAS), with
/// the coefficients of their Fortran code rodas.f, subroutine ROCOE, METH = 1 (the literals
/// A21 = 0.1544000000000000D+01 ... D35 = -0.6594389125716872D+01, copied here as written there;
/// checked identical to OrdinaryDiffEq.jl's Rodas4Tableau). 6 stages, order 4, embedded order 3
/// (y1_hat = the input of stage 6, so the error is u_6), dense output of order 3. Stages 5 and 6
/// are taken at alpha = 1 with gamma_i = 0; m_i = a_6i, m_6 = 1 (stiffly accurate).
inline constexpr Tableau kRodas4 = {
    "RODAS4",
    6,
    4,
    3,
    3,
    0.25,
    {{0, 0, 0, 0, 0, 0, 0, 0},
     {1.544000000000000, 0, 0, 0, 0, 0, 0, 0},
     {0.9466785280815826, 0.2557011698983284, 0, 0, 0, 0, 0, 0},
     {3.314825187068521, 2.896124015972201, 0.9986419139977817, 0, 0, 0, 0, 0},
     {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0, 0, 0, 0},
     {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1, 0, 0, 0},
     {0, 0, 0, 0, 0, 0, 0, 0},
     {0, 0, 0, 0, 0, 0, 0, 0}},
    {{0, 0, 0, 0, 0, 0, 0, 0},
     {-5.668800000000000, 0, 0, 0, 0, 0, 0, 0},
     {-2.430093356833875, -0.2063599157091915, 0, 0, 0, 0, 0, 0},
     {-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0, 0, 0, 0, 0},
     {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0, 0, 0, 0},
     {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
      -6.058818238834054, 0, 0, 0},
     {0, 0, 0, 0, 0, 0, 0, 0},
     {0, 0, 0, 0, 0, 0, 0, 0}},
    {0, 0.386, 0.21, 0.63, 1, 1, 0, 0},
    {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0, 0, 0, 0},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1, 1, 0, 0},
    {0, 0, 0, 0, 0, 1, 0, 0},
    2,
    {{10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823,
      1.025137723295662, 0, 0, 0},
     {-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386,
      -6.594389125716872, 0, 0, 0},
     {0, 0, 0, 0, 0, 0, 0, 0}}};

/// Rodas5P: G. Steinebach, "Construction of Rosenbrock-Wanner method Rodas5P and numerical
/// benchmarks within the Julia Differential Equations package", BIT Numer. Math. 63, 27 (2023).
/// Coefficients as published with the paper in OrdinaryDiffEq.jl (Steinebach's contribution),
/// lib/OrdinaryDiffEqRosenbrock/src/rosenbrock_tableaus.jl, function Rodas5PTableau (matrices
/// A, C, vectors c (stage times), d (gamma_i) and H), literals copied as written there. 8 stages,
/// order 5, embedded order 4 (y1_hat = the input of stage 8, error u_8), dense output of order 4
/// (the paper's design goal; verified by the order conditions in tests/test_rosenbrock.cpp).
inline constexpr Tableau kRodas5P = {
    "Rodas5P",
    8,
    5,
    4,
    4,
    0.21193756319429014,
    {{0, 0, 0, 0, 0, 0, 0, 0},
     {3.0, 0, 0, 0, 0, 0, 0, 0},
     {2.849394379747939, 0.45842242204463923, 0, 0, 0, 0, 0, 0},
     {-6.954028509809101, 2.489845061869568, -10.358996098473584, 0, 0, 0, 0, 0},
     {2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641, 0, 0, 0,
      0},
     {-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
      0.030198172008377946, 0, 0, 0},
     {-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
      0.030198172008377946, 1, 0, 0},
     {-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
      0.030198172008377946, 1, 1, 0}},
    {{0, 0, 0, 0, 0, 0, 0, 0},
     {-14.155112264123755, 0, 0, 0, 0, 0, 0, 0},
     {-17.97296035885952, -2.859693295451294, 0, 0, 0, 0, 0, 0},
     {147.12150275711716, -1.41221402718213, 71.68940251302358, 0, 0, 0, 0, 0},
     {165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306, 0, 0, 0, 0},
     {24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125,
      -0.6610691825249471, 0, 0, 0},
     {30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783,
      -19.097331116725623, -28.087943162872662, 0, 0},
     {37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047,
      -40.06618937091002, -54.66780262877968, -9.48861652309627, 0}},
    {0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716, 0.4288403609558664, 1, 1, 1},
    {0.21193756319429014, -0.42387512638858027, -0.3384627126235924, 1.8046452872882734,
     2.325825639765069, 0, 0, 0},
    {-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
     0.030198172008377946, 1, 1, 1},
    {0, 0, 0, 0, 0, 0, 0, 1},
    3,
    {{25.948786856663858, -2.5579724845846235, 10.433815404888879, -2.3679251022685204,
      0.524948541321073, 1.1241088310450404, 0.4272876194431874, -0.17202221070155493},
     {-9.91568850695171, -0.9689944594115154, 3.0438037242978453, -24.495224566215796,
      20.176138334709044, 15.98066361424651, -6.789040303419874, -6.710236069923372},
     {11.419903575922262, 2.8879645146136994, 72.92137995996029, 80.12511834622643,
      -52.072871366152654, -59.78993625266729, -0.15582684282751913, 4.883087185713722}}};

}  // namespace tcpfinger::rosenbrock
