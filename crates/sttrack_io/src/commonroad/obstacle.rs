//! CommonRoad obstacles and their states → [`Trajectory`].

use super::{CommonRoad, child, children};
use crate::road::RoadError;
use crate::road::xml::Ctx;
use roxmltree::Node;
use sttrack::Timestamp;
use sttrack::trajectory::{Sample, Trajectory};

/// One obstacle of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// `id`.
    pub id: String,
    /// `dynamic` or `static` (2018b `<role>`; 2020a from the element name, `environment` and
    /// `phantom` too).
    pub role: String,
    /// `<type>` (`car`, `truck`, `pedestrian`, …).
    pub kind: String,
    /// The exact states, `<initialState>` first, in file order.
    pub states: Vec<ObstacleState>,
    /// The first state that is not exact (an interval or a shape), if any: such an obstacle
    /// has no trajectory.
    pub uncertain: Option<StateError>,
    /// XML path of the obstacle element.
    pub path: String,
}

/// One exact obstacle state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleState {
    /// Time step (time = step × `timeStepSize`).
    pub time_step: i64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// `<orientation>`, rad counter-clockwise from east.
    pub orientation: Option<f64>,
    /// `<velocity>`, m/s.
    pub velocity: Option<f64>,
    /// `<acceleration>`, m/s².
    pub acceleration: Option<f64>,
}

/// Why a state cannot be used as an exact pose.
#[derive(Debug, Clone, PartialEq)]
pub struct StateError {
    /// XML path of the element.
    pub path: String,
    /// What it is.
    pub message: String,
}

/// A state value: exact, or uncertain (an interval).
enum Value {
    Exact(f64),
    Uncertain(String),
}

impl Ctx<'_> {
    /// `<exact>` or `<intervalStart>/<intervalEnd>` inside `n`.
    fn value(&self, n: Node, path: &str) -> Result<Value, RoadError> {
        if let Some(e) = child(n, "exact") {
            return Ok(Value::Exact(self.text_num(e, &format!("{path}/exact"))?));
        }
        if child(n, "intervalStart").is_some() || child(n, "intervalEnd").is_some() {
            return Ok(Value::Uncertain(format!(
                "{path}: an interval, not an exact value"
            )));
        }
        // 2018b writers sometimes put the number directly in the element
        self.text_num(n, path).map(Value::Exact)
    }

    fn optional(
        &self,
        n: Node,
        path: &str,
        name: &'static str,
        uncertain: &mut Option<String>,
    ) -> Result<Option<f64>, RoadError> {
        let Some(c) = child(n, name) else {
            return Ok(None);
        };
        match self.value(c, &format!("{path}/{name}"))? {
            Value::Exact(v) => Ok(Some(v)),
            Value::Uncertain(m) => {
                uncertain.get_or_insert(m);
                Ok(None)
            }
        }
    }

    /// One `<initialState>` or `<state>`: the exact state, or what makes it uncertain.
    fn state(&self, n: Node, path: &str) -> Result<Result<ObstacleState, StateError>, RoadError> {
        let mut uncertain = None;
        let time =
            child(n, "time").ok_or_else(|| self.err(path, "missing element <time>".into()))?;
        let time_step = match self.value(time, &format!("{path}/time"))? {
            Value::Exact(v) if v.fract() == 0.0 && v.abs() < 1e15 => v as i64,
            Value::Exact(v) => {
                return Err(self.err(
                    &format!("{path}/time"),
                    format!("expected an integer time step, got {v}"),
                ));
            }
            Value::Uncertain(m) => {
                uncertain = Some(m);
                0
            }
        };
        let pos = child(n, "position")
            .ok_or_else(|| self.err(path, "missing element <position>".into()))?;
        let ppath = format!("{path}/position");
        let (x, y) = match child(pos, "point") {
            Some(p) => self.xy_point(p, &format!("{ppath}/point"))?,
            None => {
                let shape = pos
                    .children()
                    .find(Node::is_element)
                    .map_or("nothing", |c| c.tag_name().name());
                uncertain.get_or_insert(format!(
                    "{ppath}: a <{shape}>, not a <point> (an uncertain position)"
                ));
                (0.0, 0.0)
            }
        };
        let orientation = self.optional(n, path, "orientation", &mut uncertain)?;
        let velocity = self.optional(n, path, "velocity", &mut uncertain)?;
        let acceleration = self.optional(n, path, "acceleration", &mut uncertain)?;
        Ok(match uncertain {
            Some(message) => Err(StateError {
                path: path.to_string(),
                message,
            }),
            None => Ok(ObstacleState {
                time_step,
                x,
                y,
                orientation,
                velocity,
                acceleration,
            }),
        })
    }

    /// One obstacle element (2018b `<obstacle>` or 2020a `<…Obstacle>`).
    pub(super) fn obstacle(&self, n: Node) -> Result<Obstacle, RoadError> {
        let tag = n.tag_name().name();
        let id = n.attribute("id").unwrap_or("").to_string();
        let path = format!("/commonRoad/{tag}[@id='{id}']");
        let text = |name| {
            child(n, name)
                .and_then(|c| c.text())
                .map(|t| t.trim().to_string())
        };
        let role =
            text("role").unwrap_or_else(|| tag.strip_suffix("Obstacle").unwrap_or(tag).to_string());
        let mut states = Vec::new();
        let mut uncertain = None;
        let mut push = |r: Result<ObstacleState, StateError>| match r {
            Ok(s) => states.push(s),
            Err(e) => {
                uncertain.get_or_insert(e);
            }
        };
        if let Some(s) = child(n, "initialState") {
            push(self.state(s, &format!("{path}/initialState"))?);
        }
        if let Some(tr) = child(n, "trajectory") {
            for (i, s) in children(tr, "state").enumerate() {
                push(self.state(s, &format!("{path}/trajectory/state[{}]", i + 1))?);
            }
        }
        Ok(Obstacle {
            kind: text("type").unwrap_or_default(),
            role,
            states,
            uncertain,
            path,
            id,
        })
    }
}

impl CommonRoad {
    /// The obstacle with id `id`, or an error listing the dynamic obstacles.
    pub fn obstacle(&self, id: &str) -> Result<&Obstacle, RoadError> {
        self.obstacles.iter().find(|o| o.id == id).ok_or_else(|| {
            self.not_found(format!(
                "no obstacle `{id}` (dynamic obstacles: {})",
                self.dynamic_ids()
            ))
        })
    }

    /// Ids of the obstacles with a usable trajectory, comma separated.
    pub fn dynamic_ids(&self) -> String {
        let ids: Vec<&str> = self
            .obstacles
            .iter()
            .filter(|o| o.uncertain.is_none() && o.states.len() >= 2)
            .map(|o| o.id.as_str())
            .collect();
        if ids.is_empty() {
            "none".into()
        } else {
            ids.join(", ")
        }
    }

    /// The trajectory of obstacle `id` (see the module docs): time `step × timeStepSize`, the
    /// epoch at the first state.
    pub fn obstacle_trajectory(&self, id: &str) -> Result<Trajectory, RoadError> {
        let o = self.obstacle(id)?;
        let xml = |path: &str, message: String| RoadError::Xml {
            file: self.file.clone(),
            path: path.to_string(),
            message,
        };
        if let Some(u) = &o.uncertain {
            return Err(xml(
                &u.path,
                format!(
                    "obstacle `{id}` has an uncertain state ({}); sttrack judges against exact states only",
                    u.message
                ),
            ));
        }
        let first = match o.states.as_slice() {
            [first, _, ..] => first.time_step,
            _ => {
                return Err(xml(
                    &o.path,
                    format!(
                        "obstacle `{id}` ({}) has {} state(s); a trajectory needs at least 2 (dynamic obstacles: {})",
                        o.role,
                        o.states.len(),
                        self.dynamic_ids()
                    ),
                ));
            }
        };
        let ns = |step: i64| step.checked_mul(self.time_step_ns);
        let epoch = ns(first).map(Timestamp);
        let samples: Option<Vec<Sample>> = o
            .states
            .iter()
            .map(|s| {
                let dt = ns(s.time_step.checked_sub(first)?)?;
                let mut out = Sample::new(
                    Timestamp(dt).as_secs_f64(),
                    s.x,
                    s.y,
                    s.velocity.unwrap_or(0.0),
                    s.orientation.unwrap_or(0.0),
                );
                out.accel = s.acceleration;
                Some(out)
            })
            .collect();
        let (Some(epoch), Some(samples)) = (epoch, samples) else {
            return Err(xml(&o.path, "time steps out of range".into()));
        };
        let measured = o
            .states
            .iter()
            .all(|s| s.orientation.is_some() && s.velocity.is_some());
        let tr = if measured {
            Trajectory::new(epoch, samples)
        } else {
            Trajectory::from_positions(epoch, samples)
        };
        tr.map_err(|e| xml(&o.path, format!("obstacle `{id}`: {e}")))
    }
}
