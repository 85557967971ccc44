// The Action Units the panel offers, with their FACS names (Ekman, Friesen & Hager 2002),
// grouped as the FACS manual groups them. These are the AUs of the shipped rig mappings
// (renderer/data/au_mapping_*.json); `sided` says whether the rig moves each side on its own
// (the side control is offered for every AU: a one-sided request on a symmetric AU is
// averaged by the rig).

export const AU_GROUPS = [
  {
    name: 'Upper face',
    aus: [
      [1, 'Inner brow raiser'], [2, 'Outer brow raiser'], [4, 'Brow lowerer'],
      [5, 'Upper lid raiser'], [6, 'Cheek raiser'], [7, 'Lid tightener'],
      [41, 'Lid droop'], [42, 'Slit'], [43, 'Eyes closed'], [44, 'Squint'],
      [45, 'Blink'], [46, 'Wink'],
    ],
  },
  {
    name: 'Lower face',
    aus: [
      [9, 'Nose wrinkler'], [10, 'Upper lip raiser'], [11, 'Nasolabial deepener'],
      [12, 'Lip corner puller'], [13, 'Sharp lip puller'], [14, 'Dimpler'],
      [15, 'Lip corner depressor'], [16, 'Lower lip depressor'], [17, 'Chin raiser'],
      [18, 'Lip pucker'], [20, 'Lip stretcher'], [22, 'Lip funneler'], [23, 'Lip tightener'],
      [24, 'Lip pressor'], [25, 'Lips part'], [26, 'Jaw drop'], [27, 'Mouth stretch'],
      [28, 'Lip suck'], [29, 'Jaw thrust'], [30, 'Jaw sideways'], [33, 'Cheek blow'],
      [34, 'Cheek puff'],
    ],
  },
  {
    name: 'Head and eyes',
    aus: [
      [51, 'Head turn left'], [52, 'Head turn right'], [53, 'Head up'], [54, 'Head down'],
      [55, 'Head tilt left'], [56, 'Head tilt right'], [57, 'Head forward'], [58, 'Head back'],
      [61, 'Eyes turn left'], [62, 'Eyes turn right'], [63, 'Eyes up'], [64, 'Eyes down'],
    ],
  },
];

export const ALL_AUS = AU_GROUPS.flatMap((g) => g.aus);

export const EFFECTOR_LABELS = {
  skinTone: 'Skin tone (0 pale, 0.5 neutral, 1 flushed)',
  pupil: 'Pupil (0 constricted, 1 dilated)',
  scleraRedness: 'Sclera redness (0 pale, 1 reddened)',
  sweat: 'Sweat (0 dry, 1 maximal)',
  tearLine: 'Tear line ("misty eyes")',
};

// Series of the live plot: [key in the state JSON, label, scale to 0..1, CSS colour].
export const PLOT_SERIES = [
  ['sympathetic', 'Sympathetic /100', 0.01, '#d9534f'],
  ['parasympathetic', 'Parasympathetic /100', 0.01, '#2b7bb9'],
  ['effectors.skinTone', 'Skin tone', 1, '#e08e45'],
  ['effectors.pupil', 'Pupil', 1, '#333333'],
  ['effectors.scleraRedness', 'Sclera redness', 1, '#b5179e'],
  ['effectors.sweat', 'Sweat', 1, '#2a9d8f'],
  ['effectors.tearLine', 'Tear line', 1, '#6c8ebf'],
];
