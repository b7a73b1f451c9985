//! Array conversion and error mapping.

use crate::batch;
use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The binding newtype of the core error: every variant becomes a `ValueError` whose message
/// names the argument.
pub struct CoreError(pub crate::Error);

impl From<crate::Error> for CoreError {
    fn from(e: crate::Error) -> Self {
        Self(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        PyValueError::new_err(e.0.to_string())
    }
}

pub fn core_err(e: crate::Error) -> PyErr {
    CoreError(e).into()
}

/// Runs core code so that a Rust panic (a bug) surfaces as RuntimeError, never as a panic.
pub fn guarded<T>(f: impl FnOnce() -> crate::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(core_err),
        Err(_) => Err(PyRuntimeError::new_err(
            "internal error in the tdcr core (please report it); no result was produced",
        )),
    }
}

/// An array shape, inline up to four axes so that the per-call path does not allocate.
#[derive(Clone, PartialEq, Eq)]
pub enum Shape {
    Inline { dims: [usize; 4], ndim: usize },
    Heap(Vec<usize>),
}

impl Shape {
    pub fn new(dims: &[usize]) -> Self {
        if dims.len() <= 4 {
            let mut d = [0; 4];
            d[..dims.len()].copy_from_slice(dims);
            Self::Inline {
                dims: d,
                ndim: dims.len(),
            }
        } else {
            Self::Heap(dims.to_vec())
        }
    }

    pub fn as_slice(&self) -> &[usize] {
        match self {
            Self::Inline { dims, ndim } => &dims[..*ndim],
            Self::Heap(v) => v,
        }
    }
}

impl std::ops::Deref for Shape {
    type Target = [usize];
    fn deref(&self) -> &[usize] {
        self.as_slice()
    }
}

impl std::fmt::Debug for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.as_slice().fmt(f)
    }
}

impl<const N: usize> PartialEq<[usize; N]> for Shape {
    fn eq(&self, other: &[usize; N]) -> bool {
        self.as_slice() == other
    }
}

impl PartialEq<&[usize]> for Shape {
    fn eq(&self, other: &&[usize]) -> bool {
        self.as_slice() == *other
    }
}

/// A float64 view of an array-like argument, with its shape.
pub struct Input<'py> {
    pub shape: Shape,
    pub data: Cow<'py, [f64]>,
}

/// Converts `obj` to float64 without copying when it already is a C-contiguous float64 array.
/// Lists, tuples, integer and float32 arrays and non-contiguous arrays are converted; complex,
/// bool, string and object arrays that do not hold real numbers raise TypeError naming `arg`.
pub fn input<'py>(arg: &'static str, obj: &Bound<'py, PyAny>) -> PyResult<Input<'py>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            // SAFETY: the GIL is held for as long as the returned view lives (callers release
            // it only after copying or while holding a readonly borrow, see `map_items`), and
            // no Python code runs in between, so nothing can mutate or free the buffer.
            if let Ok(s) = unsafe { a.as_slice() } {
                let s: &'py [f64] = unsafe { std::mem::transmute::<&[f64], &'py [f64]>(s) };
                return Ok(Input {
                    shape: Shape::new(a.shape()),
                    data: Cow::Borrowed(s),
                });
            }
        }
        let ro = a.readonly();
        let view = ro.as_array();
        return Ok(Input {
            shape: Shape::new(view.shape()),
            data: Cow::Owned(view.iter().copied().collect()),
        });
    }
    slow_input(arg, obj)
}

fn slow_input<'py>(arg: &'static str, obj: &Bound<'py, PyAny>) -> PyResult<Input<'py>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let type_err = |what: String| {
        PyTypeError::new_err(format!(
            "{arg}: expected a real-valued array-like of float64 (SI units), got {what}"
        ))
    };
    let arr = match np.call_method1("asarray", (obj,)) {
        Ok(a) => a,
        Err(_) => return Err(type_err(obj.get_type().name()?.to_string())),
    };
    let untyped = arr
        .cast::<PyUntypedArray>()
        .map_err(|_| type_err("a non-array".into()))?;
    let kind = untyped.dtype().kind();
    match kind {
        b'f' | b'i' | b'u' | b'O' => {}
        _ => {
            return Err(type_err(format!(
                "an array of dtype {}",
                untyped.dtype().str()?
            )))
        }
    }
    let converted = match arr.call_method1("astype", (np.getattr("float64")?,)) {
        Ok(c) => c,
        Err(_) => {
            return Err(type_err(
                "an object array that does not hold real numbers".into(),
            ))
        }
    };
    let a = converted
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| type_err("an unconvertible object".into()))?;
    let ro = a.readonly();
    let view = ro.as_array();
    Ok(Input {
        shape: Shape::new(view.shape()),
        data: Cow::Owned(view.iter().copied().collect()),
    })
}

/// An integer argument (count or index) ≥ `min`; bools and negative values are refused with
/// an exception naming `arg` (never an OverflowError).
pub fn int_arg(arg: &'static str, obj: &Bound<'_, PyAny>, min: i64) -> PyResult<usize> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{arg}: expected an integer, got bool"
        )));
    }
    let v: i64 = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{arg}: expected an integer, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    if v < min {
        return Err(PyValueError::new_err(format!(
            "{arg}: must be an integer >= {min}, got {v}"
        )));
    }
    Ok(v as usize)
}

/// An optional integer argument, see [`int_arg`].
pub fn opt_int_arg(
    arg: &'static str,
    obj: Option<&Bound<'_, PyAny>>,
    min: i64,
) -> PyResult<Option<usize>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => int_arg(arg, o, min).map(Some),
    }
}

/// The number of elements of an output shape; ValueError when it overflows.
pub fn checked_size(shape: &[usize]) -> PyResult<usize> {
    shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .filter(|&n| n < (1usize << 56))
        .ok_or_else(|| PyValueError::new_err(format!("the result of shape {shape:?} is too large")))
}

/// An uninitialised float64 array (callers write every element). Large ones are allocated by
/// numpy itself, so that a failed allocation is a MemoryError, never a panic.
pub fn new_array<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if checked_size(shape)? <= 1 << 20 {
        // SAFETY: uninitialised f64s are never read: the caller writes all of them, or the
        // array is dropped on error.
        return Ok(unsafe { PyArrayDyn::<f64>::new(py, shape, false) });
    }
    let np = py.import("numpy")?;
    let a = np.call_method1("empty", (shape.to_vec(),))?;
    a.cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyRuntimeError::new_err("numpy.empty did not return a float64 array"))
}

fn shape_str(shape: &[usize]) -> String {
    match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

thread_local! {
    /// The batch input copy of [`map_items`], kept between calls on this thread.
    static BATCH_INPUT: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Largest batch input copy kept between calls (values; 16 MB).
const KEEP_MAX: usize = 1 << 21;

/// Applies `f` to one item of length `item_len` (shape `(item_len,)`) or to each row of an
/// `(N, item_len)` batch, writing `item_out` values per item into a new array of shape
/// `item_shape` or `(N, *item_shape)`. The batch path releases the GIL and runs on rayon.
///
/// Contract: `f` writes every one of its `item_out` output values (the arrays are created
/// uninitialised, so the core's own zero-fill is not repeated). On error the array is dropped.
pub fn map_items<'py, F>(
    py: Python<'py>,
    arg: &'static str,
    what: &str,
    obj: &Bound<'py, PyAny>,
    item_len: usize,
    item_shape: &[usize],
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
{
    map_items_into(py, arg, what, obj, item_len, item_shape, None, f)
}

/// The `out=` argument: a writeable, C-contiguous float64 array of exactly `shape`.
fn out_array<'py>(
    obj: &Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = obj.cast::<PyArrayDyn<f64>>().map_err(|_| {
        let got = match obj.cast::<PyUntypedArray>() {
            Ok(u) => format!(
                "an array of dtype {}",
                u.dtype().str().map(|s| s.to_string()).unwrap_or_default()
            ),
            Err(_) => obj
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default(),
        };
        PyTypeError::new_err(format!(
            "out: expected a float64 numpy array of shape {}, got {got}",
            shape_str(shape)
        ))
    })?;
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "out: expected shape {}, got {}",
            shape_str(shape),
            shape_str(a.shape())
        )));
    }
    if !a.is_c_contiguous() {
        return Err(PyValueError::new_err("out: expected a C-contiguous array"));
    }
    Ok(a.clone())
}

/// [`map_items`] writing into `out` when given (returned as the result), else into a new
/// array. The input is copied first whenever it could overlap `out`, so `out` may alias it.
#[allow(clippy::too_many_arguments)]
pub fn map_items_into<'py, F>(
    py: Python<'py>,
    arg: &'static str,
    what: &str,
    obj: &Bound<'py, PyAny>,
    item_len: usize,
    item_shape: &[usize],
    out: Option<&Bound<'py, PyAny>>,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
{
    let item_out: usize = checked_size(item_shape)?;
    let many =
        |data: &[f64], slice: &mut [f64]| batch::for_each(data, item_len, slice, item_out, &f);
    map_items_batched(py, arg, what, obj, item_len, item_shape, out, &f, many)
}

/// [`map_items_into`] with a batch function of its own: `many(rows, out)` computes a whole
/// (N, item_len) batch (a core batch kernel), `one` a single item.
#[allow(clippy::too_many_arguments)]
pub fn map_items_batched<'py, F, G>(
    py: Python<'py>,
    arg: &'static str,
    what: &str,
    obj: &Bound<'py, PyAny>,
    item_len: usize,
    item_shape: &[usize],
    out: Option<&Bound<'py, PyAny>>,
    f: F,
    many: G,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&[f64], &mut [f64]) -> crate::Result<()>,
    G: Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
{
    let x = input(arg, obj)?;
    checked_size(item_shape)?;
    let batch = match x.shape.as_slice() {
        [n] if *n == item_len => None,
        [n, k] if *k == item_len => Some(*n),
        s => {
            return Err(PyValueError::new_err(format!(
                "{arg}: expected shape ({item_len},) or (N, {item_len}) ({what}), got {}",
                shape_str(s)
            )))
        }
    };
    // (N, *item_shape) or item_shape, on the stack
    let mut dims = [0usize; 8];
    let nd = usize::from(batch.is_some()) + item_shape.len();
    if nd > dims.len() {
        return Err(PyValueError::new_err(format!(
            "the result would have {nd} dimensions"
        )));
    }
    let lead = usize::from(batch.is_some());
    if let Some(n) = batch {
        dims[0] = n;
    }
    dims[lead..nd].copy_from_slice(item_shape);
    let shape = &dims[..nd];
    checked_size(shape)?;
    let (out, mut guard) = match out.filter(|o| !o.is_none()) {
        Some(o) => {
            let a = out_array(o, shape)?;
            // rust-numpy's borrow check: refuses a read-only array
            let g = a.try_readwrite().map_err(|_| {
                PyValueError::new_err("out: expected a writeable array (not read-only)")
            })?;
            (a, Some(g))
        }
        None => (new_array(py, shape)?, None),
    };
    let not_contiguous = |_| PyValueError::new_err("out: expected a C-contiguous array");
    let slice: &mut [f64] = match guard.as_mut() {
        Some(g) => g.as_slice_mut().map_err(not_contiguous)?,
        // SAFETY: `out` is new and not shared with Python yet.
        None => unsafe { out.as_slice_mut() }.map_err(not_contiguous)?,
    };
    match batch {
        None => {
            let overlaps = {
                let (a, b) = (x.data.as_ptr_range(), slice.as_ptr_range());
                a.start < b.end && b.start < a.end
            };
            let owned;
            let data: &[f64] = if overlaps {
                owned = x.data.to_vec();
                &owned
            } else {
                &x.data
            };
            guarded(|| f(data, slice))?;
            Ok(out)
        }
        Some(0) => Ok(out),
        Some(_) => {
            // Own the input while the GIL is released, so no Python thread can change it. The
            // copy goes to this thread's kept buffer: fresh pages would cost a page fault each.
            let mut data = BATCH_INPUT.with(|b| std::mem::take(&mut *b.borrow_mut()));
            data.clear();
            data.extend_from_slice(&x.data);
            let res = py.detach(|| guarded(|| many(&data, slice)));
            if data.capacity() <= KEEP_MAX {
                BATCH_INPUT.with(|b| *b.borrow_mut() = data);
            }
            res?;
            Ok(out)
        }
    }
}
