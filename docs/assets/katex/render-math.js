// Typeset the math of every page with the KaTeX shipped in docs/assets/katex (nothing fetched at
// view time). pymdownx.arithmatex (generic mode) leaves \( ... \) and \[ ... \] in span/div.arithmatex;
// Material's instant navigation publishes each new page on document$.
document$.subscribe(({ body }) => {
  renderMathInElement(body, {
    delimiters: [
      { left: "\\(", right: "\\)", display: false },
      { left: "\\[", right: "\\]", display: true },
    ],
    throwOnError: false,
  });
});
