# Relaxed state adversary on AntMaze, for every base algorithm. Only umaze has a published value;
# the other mazes use it as their default.
defaults: {eps_scale: 0.05, alpha: 0.9}
levels:
  umaze: {eps_scale: 0.05, alpha: 0.9}
