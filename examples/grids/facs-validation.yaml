# A FACS validation set after FACSGen's design (Krumhuber et al. 2012): single AUs, one-sided
# AUs and common combinations at FACS intensities B, C, D and E, for FACS coders to score.
# The AU sets are expression bundles in facs-validation/ (one file each, weight 100: the
# intensity axis sets the amount). docs/STIMULI.md, "A coder study", says how to run one.
format: vagus-grid
version: 1
name: facs-validation
description: >-
  A FACS validation set after FACSGen's design: single AUs, one-sided AUs and common AU
  combinations at FACS intensities B, C, D and E (amount 0.25, 0.5, 0.75, 1.0), AUs only (no
  autonomic signs, which a coder would have to see past), with the neutral face, front view,
  one identity, 1024x1024 stills at the apex. Each item's manifest row names its AUs and
  intensity for a FACS coder to score against (docs/STIMULI.md, a coder study).
expressions: [facs-validation]
emotions:
  - neutral
  - au1
  - au2
  - au4
  - au5
  - au6
  - au7
  - au9
  - au10
  - au12
  - au14
  - au15
  - au17
  - au20
  - au23
  - au24
  - au25
  - au26
  - au2-left
  - au4-left
  - au12-left
  - au14-left
  - au1-2
  - au1-4
  - au1-2-4
  - au4-5
  - au5-7
  - au6-12
  - au9-10
  - au12-25
  - au25-26
  - au1-2-5-26
  - au4-5-7-23
  - au1-4-15
  - au9-15-16
intensities: [0.25, 0.5, 0.75, 1.0]   # FACS B, C, D, E
autonomic: [none]   # AUs only: no colour, pupils or sweat for a coder to see past
identities: [mean]
views: [front]
seed: 1
output:
  still: 2
  size: 1024x1024
performance:
  attack: 1.0
  blinks: false
  gaze: camera
