openapi: 3.1.0
info:
  title: dikslam
  description: 'DIK-SLAM as a service: robots post frames, clients read poses, maps and events. Errors are application/problem+json with a stable `type`. There is no authentication.'
  license:
    name: MIT OR Apache-2.0
  version: 0.1.0
paths:
  /healthz:
    get:
      tags:
      - ops
      summary: The process is up.
      operationId: healthz
      responses:
        '200':
          description: Alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - ops
      summary: |-
        Prometheus text exposition: frames, latency histograms per stage, sessions, queue depth,
        refusals.
      operationId: metrics_text
      responses:
        '200':
          description: Prometheus metrics
          content:
            text/plain:
              schema:
                type: string
  /readyz:
    get:
      tags:
      - ops
      summary: The database answers, so requests can be served.
      operationId: readyz
      responses:
        '200':
          description: Ready
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: The database does not answer
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/maps:
    get:
      tags:
      - maps
      summary: Every stored reference map, oldest first.
      operationId: list_maps
      responses:
        '200':
          description: All reference maps
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/MapInfo'
  /v1/maps/{id}:
    get:
      tags:
      - maps
      summary: One reference map's metadata.
      operationId: get_map
      parameters:
      - name: id
        in: path
        description: Map id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The map
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MapInfo'
        '404':
          description: Unknown map
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - maps
      summary: Deletes a reference map with its grid and keyframes.
      operationId: delete_map
      parameters:
      - name: id
        in: path
        description: Map id
        required: true
        schema:
          type: string
      responses:
        '204':
          description: Deleted
        '404':
          description: Unknown map
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/maps/{id}/image:
    get:
      tags:
      - maps
      summary: 'A reference map''s grid: `png` (default), `pgm`, ROS `yaml` or `json`.'
      operationId: get_map_image
      parameters:
      - name: id
        in: path
        description: Map id
        required: true
        schema:
          type: string
      - name: format
        in: query
        description: 'trajectory: `json` (default) or `tum`; map: `json` (default), `png`, `pgm` or `yaml`.'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: The grid
          content:
            image/png:
              schema:
                type: string
            image/x-portable-graymap:
              schema:
                type: string
            application/yaml:
              schema:
                type: string
            application/json:
              schema:
                type: object
        '404':
          description: Unknown map
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Unknown format
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions:
    get:
      tags:
      - sessions
      summary: Every session this server has seen, live or not, oldest first.
      operationId: list_sessions
      responses:
        '200':
          description: All sessions
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/SessionInfo'
    post:
      tags:
      - sessions
      summary: 'Starts a session: an engine with the preset overridden by `config`, in the given mode.'
      operationId: create_session
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateSession'
        required: true
      responses:
        '201':
          description: Session started
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionInfo'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Unknown reference map
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid session configuration
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many live sessions
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}:
    get:
      tags:
      - sessions
      summary: One session.
      operationId: get_session
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionInfo'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - sessions
      summary: Closes a session after its queued frames, optionally saving its map as a reference map.
      operationId: close_session
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      - name: save_map
        in: query
        description: Save the session's map as a reference map before closing.
        required: false
        schema:
          type: boolean
      - name: map_name
        in: query
        description: Name of the saved map; defaults to the session's name.
        required: false
        schema:
          type: string
      responses:
        '200':
          description: Closed
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Closed'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session already closed
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/events:
    get:
      tags:
      - reads
      summary: The session's events, oldest first, paged by id.
      operationId: get_events
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      - name: after
        in: query
        description: Only events with an id above this.
        required: false
        schema:
          type: integer
          format: int64
      - name: limit
        in: query
        description: At most this many (default 1000).
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      responses:
        '200':
          description: Events
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/EventEntry'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/frames:
    post:
      tags:
      - frames
      summary: |-
        Processes one frame and answers with the pose, status, events and timings. The frame is
        committed to the store before the answer is sent; a refused frame changes nothing.
      operationId: post_frame
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      requestBody:
        content:
          multipart/form-data:
            schema:
              $ref: '#/components/schemas/FrameUpload'
        required: true
      responses:
        '200':
          description: Accepted and processed
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameAck'
        '400':
          description: Malformed multipart or meta JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Stamp older than the last frame, or session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field (NaN, image size, 8-bit depth, scan layout)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Queue full; see Retry-After
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/map:
    get:
      tags:
      - reads
      summary: 'The session''s current occupancy grid: `json` (default), `png`, `pgm` or ROS `yaml`.'
      operationId: get_map
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      - name: format
        in: query
        description: 'trajectory: `json` (default) or `tum`; map: `json` (default), `png`, `pgm` or `yaml`.'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: The map
          content:
            application/json:
              schema:
                type: object
            image/png:
              schema:
                type: string
            image/x-portable-graymap:
              schema:
                type: string
            application/yaml:
              schema:
                type: string
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Unknown format
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/map/changes:
    get:
      tags:
      - reads
      summary: Regions that changed against the reference map (dynamic-environment changes).
      operationId: get_changes
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: Changed regions
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ChangeDto'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/maps:
    post:
      tags:
      - maps
      summary: Saves the live session's current map and keyframes as a reference map.
      operationId: save_map
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SaveMap'
        required: true
      responses:
        '201':
          description: Saved
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MapInfo'
        '404':
          description: Unknown session, or no map yet
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/odometry:
    post:
      tags:
      - frames
      summary: An odometry-only update between camera frames.
      operationId: post_odometry
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/OdometryPost'
        required: true
      responses:
        '200':
          description: Accepted and processed
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameAck'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Stamp older than the last frame
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Queue full; see Retry-After
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/particles:
    get:
      tags:
      - reads
      summary: The particle filter's current hypotheses (empty before the first frame).
      operationId: get_particles
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: Particles with normalised weights
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ParticleDto'
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/plan:
    get:
      tags:
      - nav
      summary: The current plan, as repaired after the latest frames.
      operationId: get_plan
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The current plan
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanDto'
        '404':
          description: Unknown session (`session-not-found`), or no plan set (`no-plan`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: The goal is set but no plan is possible now (`no-path`, `start-blocked`, `goal-blocked`, `outside-map`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - nav
      summary: |-
        Plans a path from the robot's current pose to `goal` on the session's live map (D* Lite,
        §13 costs, cells within `robot_radius` of an obstacle blocked). The plan is kept: after
        every batch of frames it is repaired incrementally, and each change is sent on the stream
        as `{"type":"plan","version":n,"plan":{...}}` (or `"problem"` when no path remains).
        A refused request leaves the previous plan as it was.
      operationId: post_plan
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PlanRequest'
        required: true
      responses:
        '200':
          description: The plan
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanDto'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Unknown session (`session-not-found`), or no map yet (`not-available`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: 'Invalid field (`invalid-field`: NaN goal, radius out of range), or no plan possible: `no-path`, `start-blocked`, `goal-blocked`, `outside-map`'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - nav
      summary: Forgets the plan; no more plan updates are computed or sent.
      operationId: delete_plan
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '204':
          description: Plan forgotten
        '404':
          description: Unknown session (`session-not-found`), or no plan set (`no-plan`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/pose:
    get:
      tags:
      - reads
      summary: The last acknowledged pose.
      operationId: get_pose
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The latest pose
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PoseEntry'
        '404':
          description: Unknown session, or no frame yet
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/stream:
    get:
      tags:
      - reads
      summary: |-
        Upgrades to a WebSocket carrying the session's poses, events and plan changes
        (`{"type":"plan","version":n,"plan":{...}}` or `"problem"`) as they happen. A client
        that falls behind by more than 256 messages gets a `{"type":"lagged","missed":n}` message.
      operationId: stream
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      responses:
        '101':
          description: Switching to WebSocket
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Session not live
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/sessions/{id}/trajectory:
    get:
      tags:
      - reads
      summary: 'Every acknowledged pose: JSON, or TUM lines of the camera pose (`t tx ty tz qx qy qz qw`).'
      operationId: get_trajectory
      parameters:
      - name: id
        in: path
        description: Session id
        required: true
        schema:
          type: string
      - name: format
        in: query
        description: 'trajectory: `json` (default) or `tum`; map: `json` (default), `png`, `pgm` or `yaml`.'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: The trajectory
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/PoseEntry'
            text/plain:
              schema:
                type: string
        '404':
          description: Unknown session
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Unknown format
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
components:
  schemas:
    CameraPoseDto:
      type: object
      description: 'The camera''s 6-DoF pose in the map frame: translation (m), unit quaternion.'
      required:
      - tx
      - ty
      - tz
      - qx
      - qy
      - qz
      - qw
      properties:
        qw:
          type: number
          format: double
        qx:
          type: number
          format: double
        qy:
          type: number
          format: double
        qz:
          type: number
          format: double
        tx:
          type: number
          format: double
        ty:
          type: number
          format: double
        tz:
          type: number
          format: double
    ChangeDto:
      type: object
      description: A region of cells that changed against the session's reference snapshot.
      required:
      - id
      - kind
      - centroid_x_m
      - centroid_y_m
      - cells
      - area_m2
      properties:
        area_m2:
          type: number
          format: double
        cells:
          type: integer
          minimum: 0
        centroid_x_m:
          type: number
          format: double
        centroid_y_m:
          type: number
          format: double
        id:
          type: integer
          format: int64
          minimum: 0
        kind:
          type: string
          description: '`removed` or `appeared`.'
    Closed:
      type: object
      description: The answer to closing a session.
      required:
      - session
      properties:
        map:
          oneOf:
          - $ref: '#/components/schemas/MapInfo'
          - type: 'null'
        session:
          $ref: '#/components/schemas/SessionInfo'
    CreateSession:
      type: object
      description: What `POST /v1/sessions` takes. Every field is optional.
      properties:
        config:
          type:
          - object
          - 'null'
          description: |-
            Overrides of the engine configuration (sensors, seed, stage switches and parameters), as
            in `GET /v1/sessions/{id}`'s `config`; unknown keys are refused.
        mode:
          type:
          - string
          - 'null'
          description: |-
            `mapping` (default), `localization` (needs `reference_map_id`) or `auto` (try every
            stored map, map anew if none matches).
        name:
          type:
          - string
          - 'null'
          description: A label for people; defaults to `session`.
        preset:
          type:
          - string
          - 'null'
          description: |-
            Engine preset the `config` overrides: `auto` (default: every stage with a lidar, those of
            `depth-camera` when the first frame has no scan), `dik`, `baseline-mcl` or `depth-camera`.
        reference_map_id:
          type:
          - string
          - 'null'
      additionalProperties: false
    EventEntry:
      type: object
      description: One stored event.
      required:
      - id
      - seq
      - stamp
      - kind
      - body
      properties:
        body:
          type: object
        id:
          type: integer
          format: int64
          description: Increasing id; pass it as `after` to page.
        kind:
          type: string
        seq:
          type: integer
          format: int64
          minimum: 0
        stamp:
          type: number
          format: double
    FrameAck:
      type: object
      description: The answer to an accepted frame.
      required:
      - seq
      - stamp
      - pose
      - camera_pose
      - camera_pose_tum
      - status
      - events
      - timings
      - queue_ms
      properties:
        camera_pose:
          $ref: '#/components/schemas/CameraPoseDto'
        camera_pose_tum:
          type: string
          description: The TUM trajectory line `t tx ty tz qx qy qz qw` of the camera.
        events:
          type: array
          items:
            type: object
          description: The engine's events of this frame, each with a `kind`.
        pose:
          $ref: '#/components/schemas/PoseDto'
        queue_ms:
          type: number
          format: double
          description: Milliseconds the frame waited in the session's queue.
        seq:
          type: integer
          format: int64
          description: Index of this frame among the session's accepted frames, from 0.
          minimum: 0
        stamp:
          type: number
          format: double
        status:
          type: string
          description: initialising, tracking, kidnapped, relocalised or lost.
        timings:
          type: array
          items:
            $ref: '#/components/schemas/TimingDto'
    FrameMeta:
      type: object
      description: What a frame's `meta` part holds (the schema clients see).
      required:
      - stamp
      properties:
        odometry:
          oneOf:
          - $ref: '#/components/schemas/OdometryMeta'
            description: Cumulative odometry pose in the robot's odometry frame.
          - type: 'null'
        scan:
          oneOf:
          - $ref: '#/components/schemas/ScanMeta'
            description: A 2-D lidar scan, laid out as the session's lidar config says.
          - type: 'null'
        stamp:
          type: number
          format: double
          description: Seconds on the robot's clock; must not go backwards within a session.
    FrameUpload:
      type: object
      description: The parts of a frame upload (`multipart/form-data`).
      required:
      - meta
      properties:
        depth:
          type:
          - string
          - 'null'
          format: binary
          description: 16-bit single-channel PNG in raw depth units, the camera's size.
        meta:
          $ref: '#/components/schemas/FrameMeta'
          description: 'JSON: stamp, optional odometry, optional scan.'
        rgb:
          type:
          - string
          - 'null'
          format: binary
          description: PNG or JPEG colour image, the camera's size.
    Health:
      type: object
      description: '`GET /healthz` and `/readyz`.'
      required:
      - status
      - live_sessions
      properties:
        live_sessions:
          type: integer
          minimum: 0
        status:
          type: string
    MapInfo:
      type: object
      description: A reference map's metadata.
      required:
      - id
      - name
      - created_at_unix_s
      - width
      - height
      - resolution_m
      - origin
      - keyframe_count
      - metadata
      properties:
        created_at_unix_s:
          type: number
          format: double
        height:
          type: integer
          format: int32
          minimum: 0
        id:
          type: string
        keyframe_count:
          type: integer
          format: int64
          minimum: 0
        metadata:
          type: object
        name:
          type: string
        origin:
          $ref: '#/components/schemas/PoseDto'
          description: Pose of cell (0, 0)'s corner in the map frame.
        resolution_m:
          type: number
          format: double
        source_session_id:
          type:
          - string
          - 'null'
        width:
          type: integer
          format: int32
          minimum: 0
    OdometryMeta:
      type: object
      description: 'Odometry pose: metres and radians.'
      required:
      - x
      - y
      - theta
      properties:
        theta:
          type: number
          format: double
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    OdometryPost:
      type: object
      description: Body of an odometry-only post.
      required:
      - stamp
      - odometry
      properties:
        odometry:
          $ref: '#/components/schemas/OdometryMeta'
        stamp:
          type: number
          format: double
      additionalProperties: false
    ParticleDto:
      type: object
      description: One weighted pose hypothesis of the particle filter.
      required:
      - x
      - y
      - theta
      - weight
      properties:
        theta:
          type: number
          format: double
        weight:
          type: number
          format: double
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    PlanDto:
      type: object
      description: A plan as the API shows it.
      required:
      - version
      - goal
      - robot_radius_m
      - frame_count
      - poses
      - length_m
      - cost
      - cells_expanded
      properties:
        cells_expanded:
          type: integer
          format: int64
          description: Cells the last search expanded (0 when nothing had changed).
          minimum: 0
        cost:
          type: number
          format: double
          description: §13 cost of the path (metres, weighted by unknown cells).
        frame_count:
          type: integer
          format: int64
          description: Frames the session had processed when the plan was last brought up to date.
          minimum: 0
        goal:
          $ref: '#/components/schemas/PointDto'
        length_m:
          type: number
          format: double
          description: Geometric length of the path, in metres.
        poses:
          type: array
          items:
            $ref: '#/components/schemas/PoseDto'
          description: From the robot's cell to the goal's cell, at cell centres, each facing the next.
        robot_radius_m:
          type: number
          format: double
        version:
          type: integer
          format: int64
          description: Goes up by one each time the plan changes (new path, or it became impossible).
          minimum: 0
    PlanMessage:
      type: object
      description: 'The plan message of the live stream: `plan` when there is a path, `problem` when not.'
      required:
      - type
      - version
      properties:
        plan:
          oneOf:
          - $ref: '#/components/schemas/PlanDto'
          - type: 'null'
        problem:
          oneOf:
          - $ref: '#/components/schemas/Problem'
          - type: 'null'
        type:
          type: string
          description: Always `plan`.
        version:
          type: integer
          format: int64
          minimum: 0
    PlanRequest:
      type: object
      description: Body of `POST /v1/sessions/{id}/plan`.
      required:
      - goal
      properties:
        goal:
          $ref: '#/components/schemas/PointDto'
          description: Where to go, in the map frame.
        robot_radius:
          type:
          - number
          - 'null'
          format: double
          description: Cells closer than this to an obstacle are blocked; metres, default 0.2, at most 2.
    PointDto:
      type: object
      description: A point in the map frame, in metres.
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    PoseDto:
      type: object
      description: 'A planar pose in the map frame: metres, radians counter-clockwise.'
      required:
      - x
      - y
      - theta
      properties:
        theta:
          type: number
          format: double
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    PoseEntry:
      type: object
      description: One acknowledged pose (as in trajectories and `GET .../pose`).
      required:
      - seq
      - stamp
      - pose
      - camera_pose
      - status
      properties:
        camera_pose:
          $ref: '#/components/schemas/CameraPoseDto'
        pose:
          $ref: '#/components/schemas/PoseDto'
        seq:
          type: integer
          format: int64
          minimum: 0
        stamp:
          type: number
          format: double
        status:
          type: string
    Problem:
      type: object
      description: A problem report as sent on the wire.
      required:
      - type
      - title
      - status
      - detail
      properties:
        detail:
          type: string
        field:
          type:
          - string
          - 'null'
          description: The request field at fault, as a dotted path (`odometry.x`, `rgb`, `config.sensors.camera`).
        status:
          type: integer
          format: int32
          minimum: 0
        title:
          type: string
        type:
          type: string
          description: Stable URI of the kind of problem, e.g. `https://dikslam.dev/problems/invalid-field`.
    SaveMap:
      type: object
      description: Body of `POST /v1/sessions/{id}/maps`.
      properties:
        name:
          type:
          - string
          - 'null'
      additionalProperties: false
    ScanMeta:
      type: object
      description: 'A scan as sent: one range per bearing from `angle_min_rad` to `angle_max_rad` inclusive.'
      required:
      - angle_min_rad
      - angle_max_rad
      - angle_increment_rad
      - range_min_m
      - range_max_m
      - ranges_m
      properties:
        angle_increment_rad:
          type: number
          format: double
        angle_max_rad:
          type: number
          format: double
        angle_min_rad:
          type: number
          format: double
        range_max_m:
          type: number
          format: float
        range_min_m:
          type: number
          format: float
        ranges_m:
          type: array
          items:
            type: number
            format: float
    SessionInfo:
      type: object
      description: A session as the API shows it.
      required:
      - id
      - name
      - mode
      - state
      - created_at_unix_s
      - frame_count
      - config
      properties:
        closed_at_unix_s:
          type:
          - number
          - 'null'
          format: double
        config:
          type: object
          description: |-
            The full engine configuration the session runs with. Under the `auto` preset its
            `stages` are settled by the first frame with a scan or a depth image, and shown so from
            then on (`depth_camera_auto` false).
        created_at_unix_s:
          type: number
          format: double
        frame_count:
          type: integer
          format: int64
          minimum: 0
        id:
          type: string
        last_stamp:
          type:
          - number
          - 'null'
          format: double
        mode:
          type: string
        name:
          type: string
        reference_map_id:
          type:
          - string
          - 'null'
        state:
          type: string
          description: open, closed, or interrupted (the server restarted while it was open).
    TimingDto:
      type: object
      description: Milliseconds one pipeline stage took.
      required:
      - stage
      - ms
      properties:
        ms:
          type: number
          format: double
        stage:
          type: string
tags:
- name: sessions
  description: One engine per robot run
- name: frames
  description: Sensor data in
- name: reads
  description: Poses, trajectories, events, live stream
- name: maps
  description: Reference maps for cross-session relocalisation
- name: ops
  description: Health and metrics
- name: nav
  description: Path planning on the live map
