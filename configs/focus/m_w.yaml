# A single focus measure: m_w.
defaults:
  - /schema/focus@_here_
  - _self_
name: m_w
measures: [m_w]
