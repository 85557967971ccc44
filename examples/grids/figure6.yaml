# The YAML twin of figure6.json: the same grid, so the same item ids and BML (docs/STIMULI.md).
format: vagus-grid
version: 1
name: figure6
description: >-
  The paper's Figure 6 (Tisserand et al., IVA 2020) as a stimulus set: happiness and fear at
  full intensity, each with autonomic signs consistent with the expression (happiness
  parasympathetic, fear sympathetic) and inconsistent ones (the tones swapped), frontal, one
  identity, settled stills at 30 s.
# Figure 6's fear exactly (AU20 at 0.38; the built-in bundle has 0.75).
expressions: [figure6]
emotions: [happiness, fear]
intensities: [1.0]
autonomic: [consistent, inconsistent]
identities: [mean]
views: [front]
lights: [100]
seed: 1
output:
  still: 30
  size: 1024x1024
  character: ict
