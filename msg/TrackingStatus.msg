# What limits or stops smooth_trajectory_generation this cycle (topic `~status`, every cycle).
# Codes 0-6 mean what MoveIt Servo's StatusCode values mean; 7 and up are this project's.
int8 INVALID = -1
int8 NO_WARNING = 0
int8 DECELERATE_FOR_APPROACHING_SINGULARITY = 1   # smallest singular value below ~singularity_warn: damping grows, motion slows
int8 HALT_FOR_SINGULARITY = 2                     # below ~singularity_halt and moving towards it: joint velocity zero
int8 DECELERATE_FOR_COLLISION = 3                 # the clearance guard slows the approach to a sphere (a link within 20 mm), or lets the arm leave the margin
int8 HALT_FOR_COLLISION = 4                       # the clearance guard holds the arm: the next point would take a link within the margin (arm.min_clearance_m)
int8 JOINT_BOUND = 5                              # a joint brakes before its position limit (whole vector scaled)
int8 DECELERATE_FOR_LEAVING_SINGULARITY = 6       # (not used: leaving a singularity is never slowed)
int8 VELOCITY_LIMIT = 7                           # joint velocity vector scaled down to the URDF velocity limits
int8 WAITING = 10                                 # not streaming yet: waiting for state, reference, enable
int8 APPROACHING_START = 11                       # moving to the path's first point, the reference clock not started
int8 HOLDING_GOAL = 12                            # reference finished, holding the goal
int8 DONE = 13                                    # goal held within tolerance; streaming ended
int8 STOPPED_STALE_STATE = 20                     # joint_states older than ~stale_state_timeout_s: streaming stopped
int8 STOPPED_ROBOT_ERROR = 21                     # robot_status in_error (alarm): streaming stopped
int8 STOPPED_E_STOP = 22                          # robot_status e_stopped: streaming stopped
int8 STOPPED_DRIVES_OFF = 23                      # robot_status drives_powered false: streaming stopped
int8 STOPPED_SHUTDOWN = 24                        # node shutting down (Ctrl-C): streaming stopped
int8 STOPPED_FAULT = 25                           # any other reason the node stopped the arm (see message)
int8 STOPPED_REFUSED = 26                         # the controller refused a streamed point (motion_refused, e.g. 3011): streaming stopped
int8 STOPPED_COLLISION = 27                       # held by the clearance guard longer than ~collision_halt_timeout_s, or the path would breach the margin: stopped

Header header
int8 code
string message                 # human-readable reason, names the joint or the value when it helps
float64 velocity_scale         # factor applied to the joint velocity vector this cycle (1 = none)
float64 min_singular_value     # smallest singular value of the 6x6 Jacobian at the predicted state
float64 damping                # DLS damping k used this cycle (grows near a singularity)
float64 latency_used_s         # command-to-motion delay the loop compensates this cycle (s)
float64 latency_estimate_s     # online estimate of that delay (s), -1 before the first estimate
int8 limiting_joint            # index (0-5) of the joint that set velocity_scale, -1 if none
float64 clearance_m            # smallest whole-arm clearance of this cycle's command to any sphere (m; the guard's, NaN without spheres or outside streaming)
