// A controller written in Python, stepped from the native loop (loop="hybrid"): the
// plant, drive, motor, sensors and records run in C++, and every control step calls
//
//     command(t, q, v, qa, va, ref, record) -> u
//
// a closure of smcvel_pin.sim.native.HybridLoop, which calls the controller's step() (or
// compute()) through the Python loop's call_controller (python_loop.py): the same signals,
// the same typed errors, the command as a list of floats. q, v are two Python lists
// updated in place, as the Python loop's plant.q, plant.v, or with sensors (fresh_lists)
// two new lists per step, as the Python loop's measurements; qa, va two float64 numpy
// arrays whose memory is written here; ref a new list [q̇_d, q̈_d, ψ_d] per step. Any
// Python exception propagates (nb::python_error) to the loop, which notes the step. The
// GIL is held throughout.
#pragma once

#include "controllers.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <stdexcept>

namespace smcvel
{
  namespace nb = nanobind;

  // The list and float accessors. The stable ABI (an abi3 build: nanobind's STABLE_ABI
  // defines Py_LIMITED_API) has no unchecked macros, so there they are the checked
  // functions: the same values (on exact lists and floats), a call each instead of a load.
  namespace cpython
  {
#ifdef Py_LIMITED_API
    inline Py_ssize_t list_size(PyObject * list) { return PyList_Size(list); }
    inline PyObject * list_item(PyObject * list, int j) { return PyList_GetItem(list, j); }
    inline void fill_list(PyObject * list, int j, PyObject * x) { PyList_SetItem(list, j, x); }
    inline double float_value(PyObject * x) { return PyFloat_AsDouble(x); }
#else
    inline Py_ssize_t list_size(PyObject * list) { return PyList_GET_SIZE(list); }
    inline PyObject * list_item(PyObject * list, int j) { return PyList_GET_ITEM(list, j); }
    inline void fill_list(PyObject * list, int j, PyObject * x) { PyList_SET_ITEM(list, j, x); }
    inline double float_value(PyObject * x) { return PyFloat_AS_DOUBLE(x); }
#endif
  } // namespace cpython

  class PythonController final : public Controller
  {
  public:
    using Array = nb::ndarray<double, nb::c_contig, nb::device::cpu, nb::ndim<1>>;

    PythonController(int n, nb::object command, nb::object qa, nb::object va, bool fresh_lists)
    : n_(n)
    , fresh_lists_(fresh_lists)
    , command_(std::move(command))
    , qa_(std::move(qa))
    , va_(std::move(va))
    , q_(list_of(nullptr, n))
    , v_(list_of(nullptr, n))
    {
      // float64, C-contiguous, never a converted copy (the pointers below must stay valid)
      const Array a = nb::cast<Array>(qa_, false), b = nb::cast<Array>(va_, false);
      if (a.shape(0) != static_cast<std::size_t>(n) || b.shape(0) != static_cast<std::size_t>(n))
        throw std::invalid_argument("the Python controller's qa and va must have n values");
      qa_data_ = a.data();
      va_data_ = b.data();
    }

    void step(double t, const double * q, const double * v, const double * ref, double * u,
              double * sig) override
    {
      const int n = n_;
      // new lists with sensors, or when the controller resized ours (not allowed, but no
      // reason to fail here)
      if (fresh_lists_ || cpython::list_size(q_.ptr()) != n || cpython::list_size(v_.ptr()) != n)
      {
        q_ = list_of(q, n);
        v_ = list_of(v, n);
      }
      else
        for (int j = 0; j < n; ++j)
        {
          set(q_.ptr(), j, q[j]);
          set(v_.ptr(), j, v[j]);
        }
      for (int j = 0; j < n; ++j)
      {
        qa_data_[j] = q[j];
        va_data_[j] = v[j];
      }
      nb::object row = list_of(ref, 3 * n);
      nb::object time = nb::steal(float_of(t));
      PyObject * args[] = {time.ptr(), q_.ptr(), v_.ptr(), qa_.ptr(), va_.ptr(), row.ptr(),
                           sig != nullptr ? Py_True : Py_False};
      nb::object out = nb::steal(PyObject_Vectorcall(command_.ptr(), args, 7, nullptr));
      if (!out.is_valid())
        throw nb::python_error();
      // command() checked the controller's command and made it a list of n floats
      PyObject * cmd = out.ptr();
      if (!PyList_CheckExact(cmd) || cpython::list_size(cmd) != n)
        throw std::logic_error("HybridLoop's command must return a list of n floats");
      for (int j = 0; j < n; ++j)
      {
        PyObject * x = cpython::list_item(cmd, j);
        if (!PyFloat_CheckExact(x))
          throw std::logic_error("HybridLoop's command must return a list of n floats");
        u[j] = cpython::float_value(x);
      }
    }

    int n_signals() const override { return 0; } // logged by Python (HybridLoop)
    bool releases_gil() const override { return false; }

  private:
    static PyObject * float_of(double x)
    {
      PyObject * f = PyFloat_FromDouble(x);
      if (f == nullptr)
        throw nb::python_error();
      return f;
    }

    // A new list of the n values x (zeros when x is nullptr)
    static nb::object list_of(const double * x, int n)
    {
      nb::object list = nb::steal(PyList_New(n));
      if (!list.is_valid())
        throw nb::python_error();
      for (int j = 0; j < n; ++j)
        cpython::fill_list(list.ptr(), j, float_of(x == nullptr ? 0.0 : x[j]));
      return list;
    }

    static void set(PyObject * list, int j, double x)
    {
      // steals the new float, drops the old one; fails if the controller shortened the list
      if (PyList_SetItem(list, j, float_of(x)) < 0)
        throw nb::python_error();
    }

    int n_;
    bool fresh_lists_;
    nb::object command_, qa_, va_;
    nb::object q_, v_;
    double * qa_data_ = nullptr;
    double * va_data_ = nullptr;
  };
} // namespace smcvel
