//! A figure's data: its series, axes and plot (what [`super::render`]
//! draws), and the figure size.

/// Figure size in pixels (one panel).
pub const SIZE: (u32, u32) = (800, 600);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line through the points (a continuous quantity).
    Line,
    /// A line with a dot at each point (a continuous quantity, sampled).
    LinePoints,
    /// Dots only (discrete items: targets, parameters, poses).
    Points,
}

/// A named series of `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not in the legend).
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub mark: Mark,
    /// Index into [`COLOURS`](super::COLOURS); `None` takes the series' position in the plot.
    /// Fixed colours keep one meaning across figures (e.g. one per constraint).
    pub colour: Option<usize>,
    /// A continuous value per point, shown through the colour map (empty: none).
    pub values: Vec<f64>,
    /// One continuous value for the whole series (e.g. the height of a
    /// slice), shown through the colour map.
    pub value: Option<f64>,
    /// Half-widths of vertical error bars per point (empty: none).
    pub errors: Vec<f64>,
    /// Depth per point, 0 nearest to 1 farthest (empty: none): far points
    /// are drawn first, lighter and smaller.
    pub depth: Vec<f64>,
    /// Marker radius in pixels (0: the default, 3).
    pub size: u32,
}

impl Series {
    /// A line with dots.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            mark: Mark::LinePoints,
            colour: None,
            values: Vec::new(),
            value: None,
            errors: Vec::new(),
            depth: Vec::new(),
            size: 0,
        }
    }

    /// Dots only: discrete items.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series::new(name, points).with_mark(Mark::Points)
    }

    /// The same series in colour `COLOURS[k % 12]`.
    pub fn with_colour(mut self, k: usize) -> Self {
        self.colour = Some(k);
        self
    }

    /// The same series drawn another way.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }

    /// Colour each point by a continuous value (colour map and bar).
    pub fn with_values(mut self, values: Vec<f64>) -> Self {
        self.values = values;
        self
    }

    /// Colour the whole series by one continuous value (colour map and bar).
    pub fn with_value(mut self, value: f64) -> Self {
        self.value = Some(value);
        self
    }

    /// Markers of radius `px` pixels (e.g. small for a background cloud,
    /// large for the few items it is about).
    pub fn with_size(mut self, px: u32) -> Self {
        self.size = px;
        self
    }

    /// Vertical error bars, ± `errors[k]` at point k.
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = errors;
        self
    }
}

/// How an axis maps values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Logarithmic when every value is positive and they span more than
    /// two decades (and are not all whole numbers: indices, counts and
    /// iterations stay linear); linear otherwise.
    #[default]
    Auto,
    /// Linear.
    Linear,
    /// Logarithmic (non-positive values are dropped).
    Log,
}

/// One axis: its scale and tick rule.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// The scale.
    pub scale: Scale,
    /// Integer ticks only (counts). Also chosen automatically when every
    /// value on the axis is a whole number.
    pub counts: bool,
    /// Named positions: tick k (at value k) reads `names[k]` (parameter
    /// axes). Empty: numeric ticks.
    pub names: Vec<String>,
}

/// A 2-D plot: title, axis labels (with units) and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Caption.
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// The series (for scatter plots: one per category).
    pub series: Vec<Series>,
    /// Same scale on both axes (sections of the workspace).
    pub equal_aspect: bool,
    /// The x axis.
    pub x_axis: Axis,
    /// The y axis.
    pub y_axis: Axis,
    /// Label of the colour bar (quantity and unit), shown when a series
    /// carries continuous values.
    pub colour_label: String,
}

impl Plot {
    /// A plot without series.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_aspect: false,
            x_axis: Axis::default(),
            y_axis: Axis::default(),
            colour_label: String::new(),
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.x_axis.scale = Scale::Log;
        self
    }

    /// Logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.y_axis.scale = Scale::Log;
        self
    }

    /// Linear y axis, whatever the data's span.
    pub fn linear_y(mut self) -> Self {
        self.y_axis.scale = Scale::Linear;
        self
    }

    /// Name the x positions 0, 1, …: one tick per name (parameter axes).
    pub fn named_x(mut self, names: Vec<String>) -> Self {
        self.x_axis.names = names;
        self
    }

    /// The label of the colour bar (quantity and unit).
    pub fn colour_label(mut self, label: impl Into<String>) -> Self {
        self.colour_label = label.into();
        self
    }

    /// Same scale on both axes.
    pub fn equal(mut self) -> Self {
        self.equal_aspect = true;
        self
    }
}
