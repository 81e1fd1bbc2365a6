# The paper's own numbers (shared paper: raorl-paper.md), which `raorl report` prints beside ours.
# D4RL-normalised scores. A cell is [mean, std], or [mean] where the paper prints a single number.

# Table 1 (Section 5.1), MuJoCo rows. RAORL's cells are mean ± std over 4 seeds; the baselines'
# single numbers are those the paper copied from the ReBRAC, S4RL, RAMBO and ATAC papers. The paper
# prints a "Mujoco Average" of 90.9 for RAORL; the mean of its nine rows is 91.1.
table1:
  halfcheetah:
    medium: {RAORL: [66.1, 1.2], ReBRAC: [65.5], TD3+BC: [42.8], IQL: [47.4]}
    medium-replay: {RAORL: [51.0, 0.4], ReBRAC: [51.0], TD3+BC: [43.3], IQL: [44.2]}
    medium-expert: {RAORL: [107.0, 3.2], ReBRAC: [101.0], TD3+BC: [97.9], IQL: [86.7]}
  hopper:
    medium: {RAORL: [102.3, 0.4], ReBRAC: [102.0], TD3+BC: [99.5], IQL: [66.3]}
    medium-replay: {RAORL: [100.4, 0.8], ReBRAC: [98.0], TD3+BC: [31.4], IQL: [94.7]}
    medium-expert: {RAORL: [108.9, 4.2], ReBRAC: [107.0], TD3+BC: [112.2], IQL: [109.6]}
  walker2d:
    medium: {RAORL: [86.8, 0.5], ReBRAC: [82.5], TD3+BC: [79.7], IQL: [78.3]}
    medium-replay: {RAORL: [85.0, 6.6], ReBRAC: [77.3], TD3+BC: [25.2], IQL: [73.9]}
    medium-expert: {RAORL: [112.2, 0.4], ReBRAC: [111.6], TD3+BC: [101.1], IQL: [91.5]}
  # Adroit rows. Our copy prints 8 numbers under the 9 headers: RAMBO's column is empty for Adroit and
  # the numbers after RAORL's are S4RL, ReBRAC, ATAC, CQL, COMBO ("-"), TD3+BC, IQL. ReBRAC's are
  # the third numbers (91.8, 154.1, ...: ReBRAC's own paper, and their mean is the printed ReBRAC
  # average 74.9), not the fourth (43.7, 136.2, ...: ATAC's). The paper prints RAORL's Adroit
  # average as 76.5; the mean of its eight rows is 76.8.
  pen:
    cloned: {RAORL: [106.6, 22.8], ReBRAC: [91.8], TD3+BC: [61.4], IQL: [37.3]}
    expert: {RAORL: [154.9, 3.9], ReBRAC: [154.1], TD3+BC: [146.0]}
  hammer:
    cloned: {RAORL: [3.7, 2.1], ReBRAC: [1.1], TD3+BC: [0.8], IQL: [2.1]}
    expert: {RAORL: [134.0, 0.6], ReBRAC: [133.8], TD3+BC: [117.0]}
  door:
    cloned: {RAORL: [0.3, 0.4], ReBRAC: [6.7], TD3+BC: [0.1], IQL: [1.6]}
    expert: {RAORL: [104.2, 2.1], ReBRAC: [104.6], TD3+BC: [84.6]}
  relocate:
    cloned: {RAORL: [0.4, 0.2], ReBRAC: [0.9], TD3+BC: [-0.1], IQL: [-0.2]}
    expert: {RAORL: [110.1, 0.7], ReBRAC: [106.6], TD3+BC: [107.3]}
  # AntMaze rows (D4RL's v2 datasets; success rate x 100), all 9 columns printed.
  antmaze:
    umaze: {RAORL: [97.5, 0.7], ReBRAC: [97.8], TD3+BC: [78.6], IQL: [87.5]}
    medium-play: {RAORL: [91.5, 3.8], ReBRAC: [84.0], TD3+BC: [3.0], IQL: [71.2]}
    large-play: {RAORL: [71.2, 16.5], ReBRAC: [60.4], TD3+BC: [0.0], IQL: [39.6]}
    umaze-diverse: {RAORL: [87.7, 7.9], ReBRAC: [88.3], TD3+BC: [71.4], IQL: [62.2]}
    medium-diverse: {RAORL: [86.7, 7.1], ReBRAC: [76.3], TD3+BC: [10.6], IQL: [70.0]}
    large-diverse: {RAORL: [68.0, 7.6], ReBRAC: [54.4], TD3+BC: [0.2], IQL: [47.5]}

# Table 2 (left, Section 5.2): IQL with and without the relaxed state adversary, 3 seeds. The
# walker2d IQL+RA cell is OCR-damaged in our copy ("1124 ± 0.6"); it is 112.4 ± 0.6.
iql_ablation:
  halfcheetah:
    medium-expert: {IQL: [86.7], IQL+RA: [93.3, 1.5]}
  hopper:
    medium-expert: {IQL: [109.6], IQL+RA: [112.0, 1.9]}
  walker2d:
    medium-expert: {IQL: [91.5], IQL+RA: [112.4, 0.6]}

# Table 2 (right, Section 5.3): RAORL's, RORL-10's and RORL-2's scores on one dataset under the
# critic-guided attack of radius eps, 4 seeds. Our copy lists a second "0.05" row (52.1, 52.5, 33.2)
# between 0.05 and 0.075, an extraction artefact; it is left out.
attack:
  dataset: [hopper, medium-expert]
  RAORL: {0.025: 72.1, 0.05: 61.2, 0.075: 53.1, 0.1: 41.7}
  # RORL (Yang et al. 2022) with n critics, the same table's baseline columns
  RORL:
    10: {0.025: 75.8, 0.05: 65.0, 0.075: 53.5, 0.1: 44.3}
    2: {0.025: 48.1, 0.05: 33.2, 0.075: 32.6, 0.1: 29.1}
