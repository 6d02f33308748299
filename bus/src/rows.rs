//! A model's variable rows from a message's table.

use model_description::Variable;

use crate::{Message, Port, Signal, Value, Whole};

/// Variable rows built from a message, for the model to finish with what is its own.
pub struct Rows<M>(Vec<Variable<M>>);

/// The signals of `fields` (the message struct's field names, in this order) as inputs
/// of `M`: continuous Reals, discrete counts.
pub fn inputs<M, P: Port<M>>(fields: &[&str]) -> Rows<M> {
    build::<M, P>(fields, |s| match s.value {
        Value::Real { unit, field } => Variable::input(s.name, unit, s.description, field),
        Value::Integer { field } => Variable::integer_input(s.name, s.description, field),
    })
}

/// The signals of `fields` as outputs of `M` (continuous unless the model says
/// [`Variable::discrete`]).
pub fn outputs<M, P: Port<M>>(fields: &[&str]) -> Rows<M> {
    build::<M, P>(fields, |s| match s.value {
        Value::Real { unit, field } => Variable::output(s.name, unit, s.description, field),
        Value::Integer { field } => Variable::integer_output(s.name, s.description, field),
    })
}

fn build<M, P: Port<M>>(fields: &[&str], row: impl Fn(Signal<M>) -> Variable<M>) -> Rows<M> {
    let mut signals = P::Message::signals::<M, P>();
    let mut rows = Vec::new();
    for f in fields {
        // Table order within a field: x, y, z.
        let (these, rest): (Vec<Signal<M>>, _) = signals.into_iter().partition(|s| s.field == *f);
        rows.extend(these.into_iter().map(&row));
        signals = rest;
    }
    Rows(rows)
}

/// The names of the signals of `fields`, in the order [`inputs`] gives them.
pub fn names<T: Message>(fields: &[&str]) -> Vec<&'static str> {
    let signals = T::signals::<T, Whole<T>>();
    fields
        .iter()
        .flat_map(|f| signals.iter().filter(move |s| s.field == *f))
        .map(|s| s.name)
        .collect()
}

impl<M> Rows<M> {
    /// The model's own wording for some rows, by name, where its meaning differs from
    /// the message's ("True position x" in the Sensors).
    pub fn describe(mut self, descriptions: &[(&str, &'static str)]) -> Self {
        for v in &mut self.0 {
            if let Some((_, d)) = descriptions.iter().find(|(n, _)| *n == v.name) {
                v.description = d;
            }
        }
        self
    }

    /// Every row finished by `f` (dependencies, ranges, variability), which may look at
    /// the row's name.
    pub fn map(self, f: impl FnMut(Variable<M>) -> Variable<M>) -> Self {
        Rows(self.0.into_iter().map(f).collect())
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<M> IntoIterator for Rows<M> {
    type Item = Variable<M>;
    type IntoIter = std::vec::IntoIter<Variable<M>>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}
