"""The caps on what one run reads and computes (docs/reference/exit-codes.md). The per-run caps are
the defaults of the options of the same names (``--max-poses`` ...), which raise them."""

MAX_YAML_BYTES = 16 * 2**20  # a config or hand file is a few kB: refuse anything over 16 MiB
MAX_ALIAS_VALUES = 100_000  # values that YAML aliases may add by repeating what they point to

DEFAULT_MAX_POSES = 100_000  # pgr grasp: poses (or contact grasps) of a config
DEFAULT_MAX_CELLS = 100_000  # pgr posegrid: cells of the grid
DEFAULT_MAX_SAMPLES = 10_000  # pgr posegrid: grasp executions per cell (initial + displaced poses)
MAX_MAGNITUDE = 1e100  # the core's cap on any number of a grasp or a result (rust/src/grasp.rs MAX_MAGNITUDE)
MAX_JOINTS = 256  # the core's cap on joints and on synergies (rust/src/grasp.rs MAX_JOINTS)
MAX_COUNT = 2**64 - 1  # u64::MAX: the core's combination counts saturate there
MAX_MESH_TRIANGLES = 2_000_000  # the core's cap on a mesh object (rust/src/geometry.rs MAX_TRIANGLES)
MAX_MESH_BYTES = 256 * 2**20  # a mesh file over 256 MiB is refused before it is read
MAX_PATTERNS = 1_000  # patterns of a heuristic file: a learned one has at most (nc+1)(nc+2)/2 (nc < 43: under 1,000)
