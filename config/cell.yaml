# The default demo cell, modelled on the paper's (Sassali & Pieters, gesture_pointer):
# a 60 x 80 cm board on a table, a RealSense D415 facing the operator across the table,
# a Franka Emika Panda beside the board.
#
# Units: metres, radians, seconds. Positions on the board are [x, y] in the workplane frame:
# origin at the lower-left corner as the camera sees it (the camera-side edge is "lower"),
# x along the lower edge towards the lower-right corner, y away from the camera, z up.
# The operator faces the camera, so their right hand is on the low-x side of the board.
name: demo cell

board:
  size: [0.80, 0.60]            # x (lower edge), y (left edge)
  markers:                      # ArUco markers centred on the corners (aruco_ros' dictionary)
    dictionary: DICT_ARUCO_ORIGINAL
    ids: [100, 101, 102, 103]   # lower-left, upper-left, upper-right, lower-right
    size: 0.08

camera:
  frame: st_cam_color_optical_frame
  intrinsics:                   # D415 colour stream at 1280 x 720 (RealSense layout)
    width: 1280
    height: 720
    fx: 920.0
    fy: 920.0
    ppx: 639.5
    ppy: 359.5
    model: inverse_brown_conrady
    coeffs: [0.0, 0.0, 0.0, 0.0, 0.0]
  depth_scale: 0.001            # metres per unit of the aligned 16-bit depth image
  pose:                         # in the workplane frame (used by the simulated camera)
    position: [0.40, -0.90, 1.00]
    look_at: [0.40, 0.68, 0.10]

robot:
  base_frame: panda_link0
  workplane_in_base:            # the workplane frame seen from the robot base
    translation: [0.20, 0.40, 0.0]
    rpy: [0.0, 0.0, -1.5707963267948966]   # board centre -> base (0.50, 0.00)

operator:                       # where the operator stands (who is the operator), and the simulated one's body
  position: [0.40, 0.85]
  shoulder_height: 0.65         # above the board
  shoulder_width: 0.38
  upper_arm: 0.30
  forearm: 0.28
  handedness: right
  zone_radius: 0.5              # who is the operator: a tracked person standing this close to position ...
  policy: nearest               # ... the nearest one
  hold: 1.0                     # seconds the operator stays chosen while not seen
  # calibration: operators/alice.yaml   # their pointing calibration (python -m app calibrate operator)

gesture:                        # the gesturing refinery
  ray: shoulder_wrist           # shoulder_wrist | elbow_wrist | eye_wrist
  buffer: 5                     # running mean of the last 5 hits on the board (the paper's)
  min_samples: 5                # hits needed before a point is given
  stale_after: 0.5              # a longer gap without hits clears the buffer
  min_confidence: 0.3           # keypoints below this confidence are missing
  depth_window: 5               # robust depth: median of valid depths in a 5 x 5 window
  depth_range: [0.2, 6.0]
  min_ray_length: 0.08          # shoulder and wrist closer than this make no ray
  track_gate: 120.0             # pixels; poses without ids join the nearest track within this
  activation: true              # only an arm that points gives samples: raised, extended, plausible bones (no
                                # ghost wrist on the other arm), the wrist still; false: any ray on the board

snap:                           # snap-to-target: which object or area is meant
  samples: 15                   # gesture points averaged for a selection (the paper's N)
  radius: 0.05                  # ... used only when every one is this close to their mean
  max_object_distance: 0.10     # the nearest object must be this close to the mean
  arm: both                     # right | left | both: which arm may select
  timeout: 20.0                 # a selection not made by then is aborted (and said)
  policy: first_valid           # first_valid | best_within_window
  window: 0.5                   # best_within_window: answers this soon after the first compete
  rule: posterior               # posterior: select once a candidate's posterior reaches threshold, ask which
                                # when two stay close | nearest: the paper's (mean of samples, nearest object)
  threshold: 0.99               # posterior: a selection needs this much
  min_samples: 5                # posterior: gesture points before it may select (often well before samples)
  uncalibrated:                 # an operator's spread (m, per axis) without calibration: the dominant arm's
    gesture_sd: 0.04            # (the paper's 3.0-3.3 cm mean error would say 2.5 cm, but then the dominant
    other_arm_gesture_sd: 0.052 # arm's ghost gestures are sure; see README), the other arm's (6.4-6.7 cm)
    sample_sd: 0.01
  learn: true                   # every pick by pointing the operator lets finish teaches the cell their offset
                                # and spread per arm (the last 20, bounded; run --save-operator FILE keeps it)
  servers:                      # the strategies asked in parallel, per target type
    object: [gesture_object, speech_object]
    area: [gesture_area, speech_area]

detection:                      # the detection filter (the reference's, bounds widened to this board)
  accepted_classes: all
  x_range: [0.20, 0.80]         # robot base frame
  y_range: [-0.40, 0.40]
  max_age: 5.0                  # seconds a detection is kept, unless 3 detector runs in a row miss it
  merge_radius: 0.03            # same-class detections closer than this are one object
  presence: 0.5                 # an instance is an object once seen in two detector runs and in this share of
                                # the runs since it appeared (within 2 s): a ghost seen once is not

dialogue:                       # how the decision layer talks
  prompt: list_objects          # list_objects ("I see: ...") | point ("Point at the object.")
  confirm: when_unsure          # a motion command heard unsure is asked back ("Pick the big bolt?"), a target
                                # pointed at unsure is asked about ("The left or the right big bolt?"), before
                                # anything moves | always: also "Confirm?" after each selection | never:
                                # nothing asked, an unsure command or target is refused
  confirm_timeout: 10.0
  default_place: [0.40, 0.50]   # where a held object goes when a pick needs the hand free
  tick_hz: 10.0                 # the tree's tick rate
  remind_after: 6.0             # no pointing for this long during a selection: the prompt again (twice at most)

groups:
  - {id: bolt, names: [bolt, bolts]}
  - {id: tool, names: [tool, tools]}
  - {id: target, names: [target, targets]}

classes:                        # the reference's targets, snake_case ids; first name is spoken
  # size: the simulated cell's box [length, width across the fingers, height] (m), mass (kg)
  - {id: allen_key, names: [allen key, hex key], groups: [tool], grasp_width: 0.008, grasp_force: 20,
     size: [0.07, 0.01, 0.01], mass: 0.02}
  - {id: screwdriver, names: [screwdriver, screw driver], groups: [tool], grasp_width: 0.02, grasp_force: 20,
     size: [0.15, 0.022, 0.022], mass: 0.06}
  - {id: big_bolt, names: [big bolt, large bolt], groups: [bolt], grasp_width: 0.022, grasp_force: 30,
     size: [0.06, 0.024, 0.024], mass: 0.08}
  - {id: pipe, names: [pipe, tube], grasp_width: 0.03, grasp_force: 30, size: [0.10, 0.032, 0.032], mass: 0.1}
  - {id: medium_bolt, names: [medium bolt], groups: [bolt], grasp_width: 0.016, grasp_force: 25,
     size: [0.05, 0.018, 0.018], mass: 0.04}
  - {id: small_bolt, names: [small bolt, little bolt], groups: [bolt], grasp_width: 0.012, grasp_force: 20,
     size: [0.04, 0.014, 0.014], mass: 0.02}
  - {id: bolt_hole, names: [bolt hole], groups: [target], graspable: false, size: [0.04, 0.04, 0.004], mass: 0.05}
  - {id: cover, names: [cover, lid], grasp_width: 0.05, grasp_force: 30, size: [0.08, 0.052, 0.012], mass: 0.1}
  - {id: elbow, names: [elbow, elbow joint], grasp_width: 0.04, grasp_force: 30, size: [0.06, 0.042, 0.04],
     mass: 0.1}
  - {id: elbow_target, names: [elbow target], groups: [target], graspable: false, size: [0.06, 0.06, 0.004],
     mass: 0.05}
  - {id: cover_target, names: [cover target], groups: [target], graspable: false, size: [0.08, 0.06, 0.004],
     mass: 0.05}
  - {id: metallic_box, names: [metallic box, metal box, box], grasp_width: 0.07, grasp_force: 40,
     size: [0.10, 0.072, 0.05], mass: 0.3}
areas:                          # place areas, 20 x 20 cm, near the operator on each side
  - {id: right_area, names: [right area, right side, right], center: [0.12, 0.45], size: [0.20, 0.20]}
  - {id: left_area, names: [left area, left side, left], center: [0.68, 0.45], size: [0.20, 0.20]}

objects:                        # what lies on the board in the demo (T1: bolts 10 cm apart)
  - {id: bb1, class: big_bolt, at: [0.25, 0.30]}
  - {id: bb2, class: big_bolt, at: [0.35, 0.30]}
  - {id: bb3, class: big_bolt, at: [0.45, 0.30]}
  - {id: bb4, class: big_bolt, at: [0.55, 0.30]}
  - {id: sb1, class: small_bolt, at: [0.25, 0.18]}
  - {id: sb2, class: small_bolt, at: [0.35, 0.18]}
  - {id: sb3, class: small_bolt, at: [0.45, 0.18]}
  - {id: sb4, class: small_bolt, at: [0.55, 0.18]}
  - {id: sd1, class: screwdriver, at: [0.40, 0.07]}

vocabulary:
  commands:
    pick: [pick, pick up, grab, take, big up]     # "big up": a transcription of "pick up"
    place: [place, put, put down, drop]
    give: [give, hand, hand over, bring]
    stop: [stop, cancel, halt, abort]
    repeat: [repeat, excuse me, say again, pardon]
  yes: [yes, yeah, yep, correct, confirm]
  no: [no, nope, wrong, incorrect]
  directions:                   # answers to "the left or the right one?" (the operator's left and right)
    left: [left, left one]
    right: [right, right one]
    near: [near, nearer, closer, near one, front]
    far: [far, farther, further, far one, back]
  # words the parser skips; any other word not in the cell's phrases makes it refuse the utterance
  fillers: [please, the, it, me, a, an, that, this, one, of, is, that's, to, in, on, into, onto, at, for, up, down,
            over, there, now, just, robot, can you, could you, would you, will you, go ahead and, i want you to]

feedback:                       # what the cell says; {placeholders} are filled in
  stopped: "Stop received. Task aborted."
  no_object_seen: "No object seen."
  point_at_object: "Point at the object."
  i_see: "I see: {objects}. Which item should be picked?"
  point_at_area: "Point at the place area."
  snapped_object: "Snapped to object {object}."
  snapped_group: "Snapped to group {group}. Point at the one you want."
  snapped_area: "Snapped to the {area}."
  confirm: "Confirm?"
  picking: "Picking the {object}."
  picked: "Picked the {object}."
  placing: "Placing the {object} in the {area}."
  placed: "Placed the {object} in the {area}."
  giving: "Handing over the {object}."
  given: "Here is the {object}."
  holding_already: "I am already holding the {object}. Placing it first."
  nothing_held: "I am not holding anything. Picking first."
  failed: "Sorry, that failed: {reason}."
  not_understood: "Sorry, I did not understand: {text}."
  queued: "I will {command} after the {current}."
  queued_instead: "I will {command} instead of {previous} after the {current}."
  nothing_to_repeat: "I have not said anything yet."
  cannot_grasp: "I cannot pick the {object}."
  confirm_command: "{command}?"   # {command}: what was understood, as a sentence ("Pick the big bolt")
  unsure_refused: "Sorry, I am not sure I heard that right: {text}."
  which: "The {first} or the {second} {object}?"    # two close candidates: "The left or the right big bolt?"
  which_class: "The {first} or the {second}?"       # ... of two classes: "The small bolt or the screwdriver?"
  unsure_target: "I am not sure which {object} you mean, so I do nothing"
  confirm_target: "The {object}?"                   # one candidate against "nothing": "The big bolt?"
  declined: "All right, I do nothing."              # "no" to a question about the target
  no_object_seen_because: "No object seen: {reason}."   # objects were detected, none is kept: why
  replaced: "I will {command} instead of the {current}."   # a command heard while a target is chosen
  out_of_reach: "The {object} is out of my reach."   # the robot refused a target it cannot reach

speech:                         # what hears the operator (python -m app listen, run --speech mic|wav:...)
  engine: whisper               # whisper (faster-whisper, tiny.en, Silero VAD) | sphinx (pocketsphinx + grammar)
  # model: my-whisper/          # your own CTranslate2 Whisper model folder (default: tiny.en from make models)
  min_confidence: 0.6           # a motion command heard less sure than this is asked back first

perception:                     # what a live cell runs (python -m app run); the simulated cell ignores it
  pose: {estimator: blazepose, threads: 2, max_people: 3}   # or {estimator: onnx, model: FILE, head: heatmap|simcc|yolo_pose|openpose}
  objects:                      # or {detector: yolo, model: FILE, layout: yolov5|yolov8, classes: {LABEL: class_id}}
    detector: aruco             # the paper's ground truth: one ArUco marker per object
    dictionary: DICT_4X4_50
    markers: {1: big_bolt, 2: big_bolt, 3: big_bolt, 4: big_bolt, 5: small_bolt, 6: small_bolt, 7: small_bolt,
              8: small_bolt, 9: screwdriver}
  detect_every: 5               # camera frames between two detector runs
