// SPDX-License-Identifier: BSD-3-Clause
// What the ignav server sends the page: every JSON message, typed (all coordinates patient LPS
// millimetres). The server writes them in one place (libs/viewer/src/protocol.cpp); the
// web_protocol test type-checks what it writes against these types, both ways: a key the server
// sends that is not declared here, or a required key it does not send, fails the test.
import type { Vec3 } from './geometry';

export interface CtDescription {
  name: string;
  url: string;
  dimensions: Vec3;
  spacing_mm: Vec3;
  origin_lps_mm: Vec3;
  /** Row-major 3x3: its columns are the i, j, k axes in LPS. */
  direction: number[];
  window: { min: number; max: number };
  range: { min: number; max: number };
}

export interface PlanPoint {
  label: string;
  p_lps_mm: Vec3;
}
export interface Trajectory {
  label: string;
  entry_lps_mm: Vec3;
  target_lps_mm: Vec3;
}
export interface Plan {
  fiducials: PlanPoint[];
  targets: PlanPoint[];
  trajectories: Trajectory[];
}

export interface Session {
  mode: 'plan' | 'navigate' | 'robot' | 'xray';
  ct: CtDescription;
  plan: Plan;
  plan_path?: string;
  [key: string]: unknown;
}

export interface TargetGuidance {
  label: string;
  distance_mm: number;
  tip_to_target_lps: Vec3;
}
export interface PathGuidance {
  label: string;
  distance_mm: number;
  depth_mm: number;
  lateral_mm: number;
  angle_deg: number;
  tip_to_line_lps: Vec3;
}
export interface NavState {
  type: 'state';
  seq: number;
  visibility: 'ok' | 'pointer_not_seen' | 'reference_not_seen' | 'stale' | 'no_data' | 'unregistered';
  age_ms: number;
  tracker: string;
  tracker_error?: string;
  frame_wall_ms?: number;
  /** Every tool with its status; p_mm (where it is, frame tools_frame) when it is tracked. */
  tools?: Array<{ name: string; status: string; p_mm?: Vec3 }>;
  tools_frame?: string;
  tip_lps_mm?: Vec3;
  pointing_lps?: Vec3;
  targets?: TargetGuidance[];
  trajectories?: PathGuidance[];
  workflow?: WorkflowStatus;
  session?: DemoStatus;
  keyboard?: KeyboardState;
}
/** A command the server refused, sent to the page that sent it. */
export interface ErrorMessage {
  type: 'error';
  /** The command's action (or its name); empty when the message itself could not be read. */
  action: string;
  text: string;
}

/** Every message of the state WebSocket. */
export type ServerMessage = NavState | ErrorMessage;

export interface KeyboardState {
  touching: string | null;
  progress: number;
  last?: { name: string; action: string; seq: number; result: string };
}

export type StepState = 'pending' | 'running' | 'computing' | 'done' | 'refused';

export interface WorkflowStatus {
  active: 'none' | 'pivot' | 'registration' | 'surface' | 'accuracy';
  tip_known: boolean;
  registered: boolean;
  registered_by: string;
  pivot: { state: StepState; poses: number; rotation_span_deg: number; seconds: number; message: string; p_tool_tip_mm?: Vec3; rms_mm?: number; poses_used?: number };
  registration: {
    state: StepState;
    current: number;
    hold_progress: number;
    fiducials: Array<{ label: string; touched: boolean; residual_mm: number; spread_mm: number }>;
    fre_mm: number | null;
    fle_estimate_mm: number;
    targets: Array<{ label: string; predicted_tre_mm: number }>;
    warnings: string[];
    /** Touches refused because they did not fit the others (made on the wrong point). */
    rejected_touches: number;
    message: string;
  };
  surface: {
    state: StepState;
    model_available: boolean;
    samples: number;
    points: number;
    coverage: number | null;
    min_coverage: number;
    search_progress: number;
    result?: { rms_mm: number; inlier_fraction: number; optimal: boolean; seconds: number };
    message: string;
  };
  accuracy: { state: StepState; label: string; hold_progress: number; checks: Array<{ label: string; error_mm: number; error_lps: Vec3 }>; message: string };
}

/** The demo's script: its phase, and the simulation's truth beside what was measured. */
export interface DemoStatus {
  phase: 'waiting' | 'pivot' | 'registration' | 'navigation' | 'failed';
  failure?: string;
  /** When the pivoting and the touches end, in seconds from the script's start. */
  pivot_s: number;
  registration_end_s: number;
  truth: { tip_error_mm?: number; targets?: Array<{ label: string; true_tre_mm: number }> };
  /** The webcam demo's first step: the camera calibrated from checkerboard views. */
  camera?: {
    views: number;
    views_rendered: number;
    board: string;
    rms_px: number;
    fx_px: number;
    fx_error_percent: number;
    cx_error_px: number;
    cy_error_px: number;
    seconds: number;
  };
}


// ------------------------------------------------------------------------------------------------
// The needle robot's page (libs/viewer/include/ignav/viewer/robot_page.hpp)
// ------------------------------------------------------------------------------------------------

/** Row-major 4x4 (16 numbers). */
export type Matrix4 = number[];
export type Joints = [number, number, number, number];

export interface AxisError {
  angle_deg: number;
  target_offset_mm: number;
  entry_offset_mm: number;
}

/** The holder found in the CT and the robot registered to it. */
export interface RobotDetection {
  beads_lps_mm: Vec3[];
  matched: number;
  model_points: number;
  /** Per model point, the index into beads_lps_mm or -1. */
  correspondence: number[];
  rms_mm: number;
  second_best: { rms_mm: number; matched: number };
  ambiguous: boolean;
  warnings: string[];
  outside_volume: number;
  T_image_holder: Matrix4;
  T_image_robot: Matrix4;
  scan_joints_mm: Joints;
  /** The box the holder's axis sweeps between the stages: 8 corners, x fastest, then y, then z. */
  workspace_lps_mm: Vec3[];
  holder: { radius_mm: number; length_mm: number };
}

/** A path against the robot's reach. */
export interface PathCheck {
  label: string;
  entry_lps_mm: Vec3;
  target_lps_mm: Vec3;
  entry_robot_mm: Vec3;
  target_robot_mm: Vec3;
  reachable: boolean;
  /** Why not (the joint or the tilt, and by how much); empty when reachable. */
  reason: string;
  joints_mm: Joints;
  residual_angle_deg: number;
  residual_offset_mm: number;
  predicted_tre_mm: number | null;
}

export interface RobotPageState {
  address: string;
  connected: boolean;
  robot_state: 'disconnected' | 'connected' | 'enabled' | 'moving' | 'fault' | null;
  joints_mm: Joints;
  T_image_holder_live: Matrix4 | null;
  phase: 'idle' | 'aligning' | 'reached' | 'failed';
  message: string;
  aligning: PathCheck | null;
  commanded_joints_mm: Joints | null;
  achieved: AxisError | null;
  move_seconds: number;
}

export interface RobotRescan {
  joints_mm: Joints;
  beads_lps_mm: Vec3[];
  matched: number;
  rms_mm: number;
  T_image_holder: Matrix4;
  achieved: AxisError;
}

// ------------------------------------------------------------------------------------------------
// The X-ray registration's page (libs/viewer/include/ignav/viewer/xray_page.hpp)
// ------------------------------------------------------------------------------------------------

/** The session's "xray" key: the views (their order is the overlays' index) and whether a known
 * component is registered after the patient. */
export interface XraySession {
  views: Array<{ name: string; columns: number; rows: number }>;
  component: boolean;
}

/** Where a registration's search stands: after each CMA-ES run (the global stage's restarts each count). */
export interface XraySearch {
  factor: number;
  level: number;
  levels: number;
  run: number;
  runs: number;
  evaluations: number;
  similarity: number;
}

export interface XrayPageState {
  phase: 'loaded' | 'patient' | 'component' | 'done' | 'failed';
  search: XraySearch | null;
  /** Every report so far, oldest first. */
  history: Array<XraySearch & { stage: 'patient' | 'component' }>;
  /** Counts the best poses' changes: the overlays and the component's mesh are redrawn when it moves. */
  revision: number;
  T_carm_ct: Matrix4;
  T_carm_component: Matrix4 | null;
  T_ct_component: Matrix4 | null;
  seconds: number;
  message: string;
  /** register_xray's report (docs/xray.md), once done. */
  result: { seconds: number; evaluations: number; similarity: { mean: number }; component?: { similarity: { mean: number }; seconds: number } } | null;
}
