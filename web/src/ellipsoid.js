// A frontier's Gaussian (mean, 3x3 covariance) as the affine map that takes
// the unit sphere to its ellipsoid: axes along the covariance's
// eigenvectors, half-lengths `sigmas` standard deviations.

/**
 * Eigen-decomposition of a symmetric 3x3 matrix (row-major, 9 numbers) by
 * cyclic Jacobi rotations. Returns {values: [l0, l1, l2], vectors: [[x,y,z] x3]}
 * (vectors[i] belongs to values[i], unit length, mutually orthogonal).
 */
export function symmetricEigen3(m) {
  // Symmetrised: a covariance that went through floats may be off by an ulp.
  const a = [
    [m[0], (m[1] + m[3]) / 2, (m[2] + m[6]) / 2],
    [(m[1] + m[3]) / 2, m[4], (m[5] + m[7]) / 2],
    [(m[2] + m[6]) / 2, (m[5] + m[7]) / 2, m[8]],
  ];
  const v = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const scale = Math.abs(a[0][0]) + Math.abs(a[1][1]) + Math.abs(a[2][2]) || 1;
  for (let sweep = 0; sweep < 32; sweep += 1) {
    const off = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2;
    if (off <= 1e-24 * scale * scale) break;
    for (const [p, q] of [[0, 1], [0, 2], [1, 2]]) {
      const apq = a[p][q];
      if (apq === 0) continue;
      // The rotation angle phi with tan(phi) = t that zeroes a[p][q] (the
      // smaller root, |phi| <= pi/4, for stability).
      const theta = (a[q][q] - a[p][p]) / (2 * apq);
      const t = (theta >= 0 ? 1 : -1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(t * t + 1);
      const s = t * c;
      for (let k = 0; k < 3; k += 1) {  // A <- A J
        const akp = a[k][p];
        const akq = a[k][q];
        a[k][p] = c * akp - s * akq;
        a[k][q] = s * akp + c * akq;
      }
      for (let k = 0; k < 3; k += 1) {  // A <- J^T A
        const apk = a[p][k];
        const aqk = a[q][k];
        a[p][k] = c * apk - s * aqk;
        a[q][k] = s * apk + c * aqk;
      }
      for (let k = 0; k < 3; k += 1) {  // V <- V J
        const vkp = v[k][p];
        const vkq = v[k][q];
        v[k][p] = c * vkp - s * vkq;
        v[k][q] = s * vkp + c * vkq;
      }
    }
  }
  return {
    values: [a[0][0], a[1][1], a[2][2]],
    vectors: [0, 1, 2].map((i) => [v[0][i], v[1][i], v[2][i]]),
  };
}

/**
 * The column-major 4x4 (THREE.Matrix4 element order) taking the unit sphere
 * to the ellipsoid of `sigmas` standard deviations, each half-axis clamped
 * to [minHalfAxis, maxHalfAxis] metres; null when the covariance is not
 * usable (missing, not finite, or no axis above `degenerateBelow`).
 */
export function ellipsoidMatrix(mean, covariance, {
  sigmas = 2, minHalfAxis = 0.1, maxHalfAxis = 4, degenerateBelow = 1e-4,
} = {}) {
  if (!Array.isArray(covariance) || covariance.length !== 9) return null;
  if (!covariance.every((x) => typeof x === 'number' && Number.isFinite(x))) return null;
  const { values, vectors } = symmetricEigen3(covariance);
  const sd = values.map((l) => Math.sqrt(Math.max(l, 0)));
  if (Math.max(...sd) * sigmas < degenerateBelow) return null;
  // A reflection would turn the sphere's faces inside out: keep det = +1.
  const [e0, e1] = vectors;
  const e2 = [e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2], e0[0] * e1[1] - e0[1] * e1[0]];
  const axes = [e0, e1, e2];
  const out = new Array(16).fill(0);
  for (let i = 0; i < 3; i += 1) {
    const h = Math.min(maxHalfAxis, Math.max(minHalfAxis, sd[i] * sigmas));
    for (let r = 0; r < 3; r += 1) out[i * 4 + r] = axes[i][r] * h;
  }
  out[12] = mean[0];
  out[13] = mean[1];
  out[14] = mean[2];
  out[15] = 1;
  return out;
}

/** A sphere of `radius` at `mean`, as ellipsoidMatrix's layout. */
export function sphereMatrix(mean, radius) {
  return [radius, 0, 0, 0, 0, radius, 0, 0, 0, 0, radius, 0, mean[0], mean[1], mean[2], 1];
}
