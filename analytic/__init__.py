"""Exact references of classical mechanics: closed forms and certified quadratures.

numpy and scipy only, vectorised over numpy arrays, no imports from the rest of
mechval. Every formula is from docs/physics.md (Fasano & Marmi,
*Analytical Mechanics*, ch. 2-3); each module names its section:

- ``constrained``: reactions of a particle on a smooth curve or surface (§1);
- ``friction``: Coulomb friction on an incline, a plane, inside a circle (§2);
- ``contact``: bounces, reflection, restitution of a spring-damper contact (§3);
- ``onedim``: one-dimensional motion by quadrature: turning points, period, t(s) (§4);
- ``curves``: the cycloid, a particle on a plane curve and on its parallel curve (§4, §5);
- ``pendulum``: the simple and compound pendulum in its three regimes (§6);
- ``oscillator``: damped and forced oscillations, resonance, energy balance (§7);
- ``sphere``: the spherical and conical pendulum, geodesics (§8);
- ``rotating_curve``: a bead on z = λ|x|ⁿ in a rotating plane (§9);
- ``winding``: a string winding round a fixed circle (§10);
- ``faceted_track``: a ball sliding on a track of flat pieces, exactly: the pieces'
  geometry, v → v cos δ at each corner (the smooth limit is §5 and §6);
- ``certified``: DOP853 at two tolerances with the difference as the error bound.

Every public function checks its inputs and raises ``ValueError`` naming the
argument and the value (see ``_checks``).
"""
