"""Exact references of classical mechanics: closed forms and certified quadratures.

numpy and scipy only, vectorised over numpy arrays, no imports from the rest of
mechval. Every formula is from ../shared/PHYSICS.md (Fasano & Marmi,
*Analytical Mechanics*, ch. 2-3); each module names its section.
"""
