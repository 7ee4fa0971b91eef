$schema: "https://json-schema.org/draft/2020-12/schema"
title: otmorph workflow configuration
description: >
  What to process. Paths are relative to the working directory. Runtime
  choices (cores, resources, directory) belong on the command line or in a
  profile, never here.
type: object
additionalProperties: false
properties:
  seed:
    description: Seed of every random choice the workflow makes (mesh surface sampling, the alignment's subsamples and rotations, the paints' random texture, the plant viewer's subset).
    type: integer
    minimum: 0
    default: 0
  synthetic:
    description: >
      Inputs the workflow generates itself. Each synthetic plant sequence
      writes its scans to <directory>/plants/<sequence>/scan_NNN.ply at the
      times listed under plants.<sequence>.scans; each synthetic paint
      writes the paint directory <directory>/paints/<paint>.
    type: object
    additionalProperties: false
    default: {}
    properties:
      directory:
        description: Where the generated scans and paints are written.
        type: string
        minLength: 1
        default: resources/synthetic
      plants:
        type: object
        default: {}
        propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            preset: {type: string, enum: [ci, large, million], default: ci, description: "Plant size: ci (a few thousand points per scan), large (about 300,000) or million (about 1,000,000)."}
            seed: {type: integer, minimum: 0, default: 0, description: Seed of the plant's shape and of the scan noise.}
            labels:
              description: Labels written into the scans.
              type: string
              enum: [consistent, inconsistent, none]
              default: consistent
            decay: {type: boolean, default: false, description: Lose one leaf between the last two scans.}
            displace:
              description: Move every scan but the first by a random turn and a 0.5–2 m shift (to exercise alignment).
              type: boolean
              default: false
      paints:
        type: object
        default: {}
        propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [model]
          properties:
            model: {type: string, enum: [sparkling_brown, weak_blue, flip_flop], description: Which paint to generate.}
            preset: {type: string, enum: [ci, full], default: ci, description: "Measurement size: ci (a few slices, small images) or full (the thesis' layout)."}
            seed: {type: integer, minimum: 0, default: 0, description: Seed of the flakes and the noise.}
  plants:
    description: Scan sequences of growing plants, one entry per sequence.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [scans]
      properties:
        scans:
          description: The scans in time order (strictly increasing times).
          type: array
          minItems: 2
          items:
            type: object
            additionalProperties: false
            required: [path, time]
            properties:
              path: {type: string, minLength: 1, description: "A scan file (.ply, .las, .laz, .e57, .pcd, .xyz, .txt, .csv, .asc, .pts, .npy, .npz, .obj, .stl, .off, .glb, .gltf) or, with labels: parts, a directory of part files."}
              time: {type: number, description: Acquisition time (any unit; frames are spaced by it).}
        labels:
          description: none (geometry only), column (a label column in each file) or parts (a directory of part files per scan).
          type: string
          enum: [none, column, parts]
          default: none
        up_axis: {type: string, enum: [x, y, z], default: z, description: The first scan's vertical axis (the frame every scan is aligned into).}
        columns:
          description: What each column of a text (.xyz, .txt, .csv, .asc, .pts) or .npy scan holds, in order, from x, y, z, red, green, blue, label, intensity, ignore (e.g. [x, y, z, intensity]); null infers it from the count (3 x y z, 4 x y z label, 6 x y z r g b, 7 x y z r g b label). Other formats name their fields themselves.
          type: [array, "null"]
          items: {type: string, enum: [x, y, z, red, green, blue, label, intensity, ignore]}
          minItems: 3
          default: null
        units:
          description: The length unit of the scans' coordinates; it sets the USD's metersPerUnit unless export.meters_per_unit is given.
          type: string
          enum: [m, cm, mm, in]
          default: m
        max_size_ratio:
          description: The largest ratio of bounding-box diagonals between successive scans; beyond it the run stops, suspecting scans in different units (plants grow, but seldom tenfold between two scans).
          type: number
          minimum: 1
          default: 10
        mesh_samples:
          description: Points sampled on the surface of a mesh input.
          type: integer
          minimum: 1
          default: 20000
        align:
          description: "How each scan is brought into the first scan's frame: icp (shorthand for {method: icp}), none (already registered), or the object."
          default: icp
          oneOf:
            - type: string
              enum: [icp, none]
            - type: object
              additionalProperties: false
              properties:
                method:
                  description: icp (each scan registered to its predecessor, thesis 4.3.1, with turns about the up axis and a search over every rotation for scans from independent sessions) or none (already registered).
                  type: string
                  enum: [icp, none]
                  default: icp
                on_failure:
                  description: error (a scan no route aligns stops the run, naming the scans and the figures) or warn (go on with the base-anchor translation; the warning goes to align.json, the log and the USD).
                  type: string
                  enum: [error, warn]
                  default: error
        segment:
          description: Hierarchical segmentation (thesis 4.3.2).
          type: object
          additionalProperties: false
          default: {}
          properties:
            k:
              description: Unlabelled scans; neighbours per point of the kNN graph.
              type: integer
              minimum: 1
              default: 15
            bifurcation_length:
              description: Unlabelled scans; the threshold c, a child subtree longer than c starts a branch.
              type: number
              exclusiveMinimum: 0
              default: 0.15
            bifurcation_unit:
              description: Unlabelled scans; c as a fraction of the plant's height, or in scan units.
              type: string
              enum: [height, units]
              default: height
            voxel_fraction:
              description: Unlabelled scans; build the graph on a voxel grid with cells of this fraction of the height (0 = raw points, the thesis' method).
              type: number
              minimum: 0
              default: 0.02
            min_segment_fraction:
              description: Unlabelled scans; merge segments with fewer than this share of the points into their parent (0 = keep all).
              type: number
              minimum: 0
              exclusiveMaximum: 1
              default: 0.01
            skeleton:
              description: Unlabelled scans; the tree the bifurcation rule runs on — auto (per sequence, the one whose segments one coarse global transport between successive scans sends to single partners most, see docs/stages.md), spanning_tree (the thesis' MST of the kNN graph) or level_sets (connected pieces of bands of geodesic distance from the lowest point; wide leaves stay whole).
              type: string
              enum: [auto, spanning_tree, level_sets]
              default: auto
            level_width:
              description: Unlabelled scans with skeleton level_sets or auto; width of a geodesic band as a fraction of the plant's height.
              type: number
              exclusiveMinimum: 0
              default: 0.04
            bifurcation_rule:
              description: Unlabelled scans with skeleton spanning_tree or auto; at a bifurcation, main_axis lets the child reaching farthest continue its parent's segment (one segment per axis, the stem whole from base to apex), thesis cuts every long child off (the stem in pieces between its junctions). The level_sets tree always cuts every long child.
              type: string
              enum: [main_axis, thesis]
              default: main_axis
            contact_distance:
              description: Labelled scans; segments closer than this are parent and child (scan units; null = 3 × median point spacing).
              type: [number, "null"]
              minimum: 0
              default: null
            root:
              description: Labelled scans; lowest (segment with the lowest point), virtual (an empty root), or the name of an input label (a part's file stem, e.g. R5, or a label column's value).
              type: [string, integer]
              default: lowest
        match:
          description: Segment matching between successive scans (thesis 4.3.3).
          type: object
          additionalProperties: false
          default: {}
          properties:
            candidates:
              description: Matchings tried for unlabelled or inconsistently labelled scans; the one whose implied motion (transport plus growth and decay) costs least is used (walk = the thesis' hierarchical walk, assignment = all segments at once with growth and decay at their cost, flow = groups of one global plan's dominant flows).
              type: array
              items: {type: string, enum: [walk, assignment, flow]}
              minItems: 1
              uniqueItems: true
              default: [walk, assignment, flow]
            consistent_labels:
              description: Labels mean the same part in every scan (match by label value); otherwise match by shape.
              type: boolean
              default: false
            growth_points:
              description: l, the points of P duplicated as the source of a grown segment (thesis 10–100).
              type: integer
              minimum: 1
              default: 30
            decay:
              description: A lost segment moves with the place it hung from and fades out there (its opacity 1 − t), or falls to the floor (the thesis' animation).
              type: string
              enum: [fall, fade]
              default: fade
            rescue_factor:
              description: Unlabelled scans; pair left-over decay and growth segments whose Wasserstein distance is at most this many times the median of the hierarchy walk's matches (0 = off).
              type: number
              minimum: 0
              default: 2.0
            wasserstein_points:
              description: Largest segment solved exactly for Wasserstein distances; larger ones are quantised (error bound reported).
              type: integer
              minimum: 10
              default: 400
        transport:
          description: Point transport within every matched segment pair (thesis 4.3.4).
          type: object
          additionalProperties: false
          default: {}
          properties:
            solver:
              description: auto (default; per segment problem, priced_sinkhorn from auto_points points on both sides together, network_simplex below), network_simplex (exact OT on the kNN support, 40x faster than sinkhorn on small problems), sinkhorn (entropic OT on the same support, the thesis' choice) or priced_sinkhorn (multiscale sparse Sinkhorn started from the coarse transport's dual, whose support gains the pairs its potentials price below zero, with a certified gap to the optimum over all pairs; on tomato4d days 1 -> 3 as whole clouds, 50k -> 180k points, 34 s certified within 1.3 % against the network simplex's 257 s and 23 %).
              type: string
              enum: [auto, network_simplex, sinkhorn, priced_sinkhorn]
              default: auto
            auto_points:
              description: auto; problems with at least this many points (source and target segment together) go to priced_sinkhorn, smaller ones to network_simplex. Measured on 2 cores at the default max_gap (where the network simplex prices its support and solves again), on the 18 segment problems of up to 36k points of tomato4d and a synthetic tree pair, the priced route was faster on all 5 problems from 32k points (2 to 12 times; subsamples of tomato4d days 1 -> 3, 57k and 115k points, 10 and 20 times); below, either could be faster (the network simplex by up to 10 times, mostly where one side holds 6 to 11 times the other's points). With guide none, auto keeps network_simplex (the priced route starts from the coarse transport).
              type: integer
              minimum: 1
              default: 32000
            k:
              description: Neighbours in each direction of the sparse kNN support.
              type: integer
              minimum: 1
              default: 15
            epsilon_factor:
              description: Sinkhorn; epsilon as this multiple of the median support edge cost.
              type: number
              exclusiveMinimum: 0
              default: 0.1
            tolerance:
              description: Sinkhorn, priced_sinkhorn and auto; marginal L1 error to stop at.
              type: number
              exclusiveMinimum: 0
              default: 0.001
            max_iterations:
              description: Sinkhorn, priced_sinkhorn and auto; iterations over all epsilon stages (priced_sinkhorn, per Sinkhorn run).
              type: integer
              minimum: 1
              default: 50000
            prealign:
              description: gaussian (move each source segment by the closed-form OT map between the two segments' Gaussians before building the kNN support, so grown or stretched segments pair by relative position) or none (the thesis' raw kNN support).
              type: string
              enum: [gaussian, none]
              default: gaussian
            guide:
              description: coarse (take the kNN support from the source moved by an exact transport between voxel clusters of both segments, so that mass moving farther than k neighbours keeps its edges; default) or none (the kNN support of the raw points, the thesis').
              type: string
              enum: [coarse, none]
              default: coarse
            coarse_clusters:
              description: Voxel clusters per segment, at most, of the coarse transport that guides the support.
              type: integer
              minimum: 1
              default: 1000
            pricing_epsilon_factor:
              description: priced_sinkhorn and auto; the largest epsilon as this multiple of the median edge cost of the starting kNN support. Epsilon starts at what max_gap asks for, within this and a sixteenth of it, and is halved while the certified gap exceeds max_gap, so this sets the speed more than the result.
              type: number
              exclusiveMinimum: 0
              default: 0.04
            max_gap:
              description: "Network simplex, priced_sinkhorn and auto; the certified gap (cost - lower bound on the optimum over all pairs) / cost every problem is solved to. Network simplex, while a problem's gap exceeds it the support gains the pairs its duals price below zero and the problem is solved again (at most 16 solves; the artifact records the gap and the solves). priced_sinkhorn starts at the epsilon the gap asks for (max_gap x the coarse transport's cost / 4) and lowers it while the gap exceeds max_gap, not below a sixteenth of pricing_epsilon_factor x the median edge cost. A problem still above it is logged as a warning. null, the network simplex solves once on the kNN support and only records its gap (priced_sinkhorn then uses 0.02)."
              type: [number, "null"]
              minimum: 0
              default: 0.02
            crossing_price:
              description: "The price mu of a unit of mass that crosses from one matched group of segments to another, as this multiple of the match's creation price lambda (match artifact, correspondence.creation_cost). The matched groups of a matching by shape are then one transport: each group gets the mass (p + q) / 2 on both sides (p, q its shares of the matched points of each scan) and mass may move between groups at |x - y|^2 + mu, so one wrong pairing can be undone where it costs more than mu; growth and decay keep their own transports, and groups matched by equal part names (consistent_labels) their own. null, every matched group alone (the thesis' segment-wise transport, with its Gaussian pre-alignment)."
              type: [number, "null"]
              minimum: 0
              default: 0.5
        frames_per_time_unit:
          description: Animation frames per unit of scan time (frames are spaced by acquisition time).
          type: number
          exclusiveMinimum: 0
          default: 4
        export:
          description: The USD animation (results/plants/<sequence>/animation.<format>).
          type: object
          additionalProperties: false
          default: {}
          properties:
            format:
              description: usdc (binary, compact) or usda (text, for reading and small cases).
              enum: [usdc, usda]
              default: usdc
            meters_per_unit:
              description: Length of one scan unit in metres (USD metersPerUnit); null = from units (m 1, cm 0.01, mm 0.001, in 0.0254).
              type: [number, "null"]
              exclusiveMinimum: 0
              default: null
            colors:
              description: "The points' displayColor: segments (one colour per segment, carried along the transport, thesis Fig. 4.8) or scan (the scans' own colours blended along each point's path; every scan must have colours)."
              type: string
              enum: [segments, scan]
              default: segments
            point_width_factor:
              description: Point diameter as a multiple of the first scan's median nearest-neighbour spacing.
              type: number
              exclusiveMinimum: 0
              default: 1.0
            viewer_points:
              description: "Most point paths per scan interval in the browser viewer (results/plants/<sequence>/viewer.html); longer intervals show a seeded random subset, said on the page."
              type: integer
              minimum: 1
              default: 200000
  paints:
    description: Measured paints, each a paint directory.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [path]
      properties:
        path: {type: string, minLength: 1, description: "A paint directory (the measured BTF slices; see docs/formats.md)."}
        statistics:
          description: The statistical flake representation (thesis 2.4, 3.3.2).
          type: object
          additionalProperties: false
          default: {}
          properties:
            max_clusters:
              description: c_max, colour clusters per slice and mip level.
              type: integer
              minimum: 1
              default: 50
            inverse_cdf_steps:
              description: Steps of the inverse CDF texture.
              type: integer
              minimum: 1
              default: 500
            random_size:
              description: Side of the pseudo-random texture (repeat wrapping).
              type: integer
              minimum: 1
              default: 480
  mixes:
    description: Mixes of two or more paints, with the weight vectors to realise.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [paints, weights]
      properties:
        paints:
          description: Two or more paint names of the paints section.
          type: array
          minItems: 2
          items: {type: string}
        weights:
          description: Weight vectors, one weight per paint, each summing to 1 (values outside [0, 1] extrapolate).
          type: array
          minItems: 1
          items:
            type: array
            items: {type: number}
        mode:
          description: >-
            What the weights move (thesis §3.4.4). full - everything; lightness - only the
            flakes' L* (the rest stays the first paint's); hue - the flakes' a*, b* and the
            analytic parameters (the flakes' L* stays the first paint's); no_hue - as full, with
            white flakes (a* = b* = 0).
          enum: [full, lightness, hue, no_hue]
          default: full
        solver:
          description: Exact LP per slice, network simplex (POT) or CBC through PuLP (the thesis' route).
          enum: [network_simplex, cbc]
          default: network_simplex
