-- Sessions, their acknowledged poses and events, keyframes, and reference maps.
-- Blobs are versioned binary encodings (first byte = version, little-endian); see src/store/codec.rs.

create table sessions (
    id                 text primary key,
    name               text not null,
    mode               text not null check (mode in ('mapping', 'localization', 'auto')),
    reference_map_id   text,
    config_json        text not null,
    state              text not null check (state in ('open', 'closed', 'interrupted')),
    created_at_unix_s  real not null,
    closed_at_unix_s   real,
    frame_count        integer not null default 0,
    last_stamp_s       real
);

create table poses (
    session_id  text not null references sessions (id) on delete cascade,
    seq         integer not null,
    stamp_s     real not null,
    x_m         real not null,
    y_m         real not null,
    theta_rad   real not null,
    status      text not null,
    cam_tx      real not null,
    cam_ty      real not null,
    cam_tz      real not null,
    cam_qx      real not null,
    cam_qy      real not null,
    cam_qz      real not null,
    cam_qw      real not null,
    primary key (session_id, seq)
);

create table events (
    id          integer primary key autoincrement,
    session_id  text not null references sessions (id) on delete cascade,
    seq         integer not null,
    stamp_s     real not null,
    kind        text not null,
    body_json   text not null
);
create index events_by_session on events (session_id, id);

create table keyframes (
    session_id  text not null references sessions (id) on delete cascade,
    idx         integer not null,
    stamp_s     real not null,
    x_m         real not null,
    y_m         real not null,
    theta_rad   real not null,
    mount_x_m   real not null,
    mount_y_m   real not null,
    mount_theta_rad real not null,
    scan        blob not null,
    signature   blob not null,
    primary key (session_id, idx)
);

create table reference_maps (
    id                 text primary key,
    name               text not null,
    source_session_id  text,
    created_at_unix_s  real not null,
    width              integer not null,
    height             integer not null,
    resolution_m       real not null,
    origin_x_m         real not null,
    origin_y_m         real not null,
    origin_theta_rad   real not null,
    chunk_rows         integer not null,
    metadata_json      text not null
);

create table map_chunks (
    map_id       text not null references reference_maps (id) on delete cascade,
    chunk_index  integer not null,
    data         blob not null,
    primary key (map_id, chunk_index)
);

create table map_keyframes (
    map_id      text not null references reference_maps (id) on delete cascade,
    idx         integer not null,
    stamp_s     real not null,
    x_m         real not null,
    y_m         real not null,
    theta_rad   real not null,
    mount_x_m   real not null,
    mount_y_m   real not null,
    mount_theta_rad real not null,
    scan        blob not null,
    signature   blob not null,
    primary key (map_id, idx)
);
